//! The bridge's command line.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

use clap::{Parser, Subcommand};

/// The port the bridge listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8420;

/// Everything [`crate::start`] needs.
#[derive(Clone, Debug)]
pub struct Config {
    /// Where the HTTP server listens.
    pub listen: SocketAddr,
    /// The folder of the pages (`stage.html`, `operator.html`, `pkg/`).
    pub www_dir: PathBuf,
    /// Where frames come from.
    pub source: SourceConfig,
    /// Record the source's raw frames to this new take file.
    pub record: Option<PathBuf>,
    /// Where the show file, the model library and dashboard takes live.
    pub data_dir: PathBuf,
}

/// The body-tracking source.
#[derive(Clone, Debug, PartialEq)]
pub enum SourceConfig {
    /// The built-in demo performers.
    Demo {
        /// Seed of the demo's noise.
        seed: u64,
    },
    /// A take or an imported recording, played through the live pipeline.
    Replay {
        /// The file.
        path: PathBuf,
        /// Speed and start.
        options: crate::source::replay::ReplayOptions,
    },
}

/// Kehastus: performers on a projected stage as 3D avatars.
#[derive(Debug, Parser)]
#[command(name = "kehastus", version, about)]
pub struct Cli {
    /// Address to listen on. The default, all interfaces, lets the projector PC, the operator's
    /// tablet and previews on the LAN connect.
    #[arg(long, default_value_t = IpAddr::V4(Ipv4Addr::UNSPECIFIED), env = "KEHASTUS_BIND")]
    pub bind: IpAddr,
    /// Port to listen on.
    #[arg(long, default_value_t = DEFAULT_PORT, env = "KEHASTUS_PORT")]
    pub port: u16,
    /// Folder with the web pages; by default `www` in the current folder or next to the binary.
    #[arg(long, env = "KEHASTUS_WWW")]
    pub www: Option<PathBuf>,
    /// Record the source's raw frames to this take file (it must not exist yet).
    #[arg(long, value_name = "FILE.take")]
    pub record: Option<PathBuf>,
    /// Folder of the show: `show.json` (settings and operator token), `models/`, `takes/`.
    #[arg(
        long,
        value_name = "DIR",
        default_value = "kehastus-data",
        env = "KEHASTUS_DATA"
    )]
    pub data: PathBuf,
    /// The body-tracking source.
    #[command(subcommand)]
    pub source: Option<SourceCommand>,
}

/// Sources to choose from on the command line.
#[derive(Debug, Subcommand)]
pub enum SourceCommand {
    /// The built-in demo performers (the default).
    Demo {
        /// Seed of the demo's noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Replay a take, or a Kinectron JSON, KinectReader CSV, NTU RGB+D .skeleton or Azure Kinect
    /// offline_processor JSON recording, through the live pipeline.
    Replay {
        /// The recording.
        file: PathBuf,
        /// Playback speed (2 = twice as fast).
        #[arg(long, default_value_t = 1.0)]
        speed: f64,
        /// Start over at the end, forever.
        #[arg(long = "loop")]
        looped: bool,
        /// Start this many seconds into the recording.
        #[arg(long, default_value_t = 0.0, value_name = "SECONDS")]
        from: f64,
    },
    /// Convert a recording in another format into a take, then exit.
    Import {
        /// The recording.
        file: PathBuf,
        /// The take to write.
        #[arg(long, short)]
        output: PathBuf,
    },
}

impl Cli {
    /// The configuration this command line asks for; `None` for `import`, which is not a show.
    pub fn into_config(self) -> Option<Config> {
        let source = match self.source {
            None => SourceConfig::Demo { seed: 1 },
            Some(SourceCommand::Demo { seed }) => SourceConfig::Demo { seed },
            Some(SourceCommand::Replay {
                file,
                speed,
                looped,
                from,
            }) => SourceConfig::Replay {
                path: file,
                options: crate::source::replay::ReplayOptions {
                    speed,
                    looped,
                    from_s: from,
                },
            },
            Some(SourceCommand::Import { .. }) => return None,
        };
        Some(Config {
            listen: SocketAddr::new(self.bind, self.port),
            www_dir: self.www.unwrap_or_else(default_www_dir),
            source,
            record: self.record,
            data_dir: self.data,
        })
    }
}

fn default_www_dir() -> PathBuf {
    let here = PathBuf::from("www");
    if here.join("stage.html").is_file() {
        return here;
    }
    // target/release/kehastus → the checkout's www/.
    std::env::current_exe()
        .ok()
        .and_then(|exe| {
            exe.ancestors()
                .map(|dir| dir.join("www"))
                .find(|dir| dir.join("stage.html").is_file())
        })
        .unwrap_or(here)
}
