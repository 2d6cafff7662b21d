//! The bridge's command line.

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::path::PathBuf;

use clap::{Parser, Subcommand};
use shared::source::{ProcessingMode, SourceChoice};

use crate::source::SensorOptions;
use crate::source::k4abt::K4aOptions;
use crate::source::k4abt::version::TrackerLayout;

/// The port the bridge listens on unless told otherwise.
pub const DEFAULT_PORT: u16 = 8420;

/// Everything [`crate::start`] needs.
#[derive(Clone, Debug)]
pub struct Config {
    /// Where the HTTP server listens.
    pub listen: SocketAddr,
    /// The folder of the pages (`stage.html`, `operator.html`, `pkg/`).
    pub www_dir: PathBuf,
    /// Where frames come from; `None` keeps the show's own choice (the demo in a new show).
    pub source: Option<SourceChoice>,
    /// Where a replay named on the command line starts, seconds.
    pub start_at_s: f32,
    /// Record the source's raw frames to this new take file.
    pub record: Option<PathBuf>,
    /// Where the show file, the model library and dashboard takes live.
    pub data_dir: PathBuf,
    /// Where the sensors' libraries are.
    pub sensors: SensorOptions,
    /// Names besides the local ones the bridge answers to (`--allow-host`).
    pub allowed_hosts: Vec<String>,
    /// How the link to the sensor nodes is made, when they feed the stage.
    pub nodes: crate::node::link::LinkOptions,
    /// Open the stage in the default browser once it is served.
    pub open_stage: bool,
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
    /// A folder to search first for the Azure Kinect / Femto libraries (`libk4a`, `libk4abt`;
    /// `k4a.dll`, `k4abt.dll`); may be given more than once. Orbbec's K4A wrapper goes here.
    #[arg(long = "k4a-dir", value_name = "DIR", env = "KEHASTUS_K4A_DIR")]
    pub k4a_dirs: Vec<PathBuf>,
    /// The Azure Kinect Body Tracking SDK's version (1.0 or 1.1), when the bridge cannot tell.
    #[arg(long, value_name = "VERSION")]
    pub k4abt_version: Option<TrackerLayout>,
    /// A folder to search first for `Kinect20.dll` and `Kinect20.Face.dll`.
    #[arg(long = "kinect2-dir", value_name = "DIR")]
    pub kinect2_dirs: Vec<PathBuf>,
    /// A name the bridge answers to besides its IP addresses, `localhost`, one-word machine
    /// names and `.local`/`.lan` names (a theatre's own DNS name for it); may be given more
    /// than once. Other names are refused, so no web page can rebind its domain to the bridge.
    #[arg(
        long = "allow-host",
        value_name = "NAME",
        env = "KEHASTUS_ALLOW_HOST",
        value_delimiter = ','
    )]
    pub allowed_hosts: Vec<String>,
    /// While the sensor nodes feed the stage: a Zenoh endpoint to listen on for them
    /// (`tcp/0.0.0.0:7447`); may be given more than once. By default Zenoh's own.
    #[arg(long = "nodes-listen", value_name = "ENDPOINT")]
    pub nodes_listen: Vec<String>,
    /// A node's Zenoh endpoint to call (`tcp/192.168.1.21:7447`); may be given more than once.
    #[arg(long = "nodes-connect", value_name = "ENDPOINT")]
    pub nodes_connect: Vec<String>,
    /// Do not find the nodes by multicast on the LAN (call them with `--nodes-connect`, or
    /// have them call `--nodes-listen`).
    #[arg(long = "nodes-no-scouting")]
    pub nodes_no_scouting: bool,
    /// Open the stage in the default browser once the show is served (a package does this
    /// by itself: see `--no-browser`).
    #[arg(long, conflicts_with = "no_browser")]
    pub open_stage: bool,
    /// Run the show in a child process, started again whenever it stops without Ctrl-C (a
    /// crash, a kill). `service install` asks for it on Windows, whose scheduled tasks do not
    /// restart what dies.
    #[arg(long)]
    pub keep_running: bool,
    /// Do not open the stage in a browser, even from a package (whose `PACKAGE` file beside
    /// the program makes a double-click open it).
    #[arg(long)]
    pub no_browser: bool,
    /// The body-tracking source; without one, the show's own choice (the demo in a new show).
    #[command(subcommand)]
    pub source: Option<SourceCommand>,
}

/// `kehastus service`'s actions.
#[derive(Debug, Subcommand)]
pub enum ServiceAction {
    /// Start the show (with the options given before `service`) whenever this user logs on:
    /// a systemd user service on Linux, a scheduled task on Windows. The source is the
    /// show's own, as the dashboard last chose it.
    Install {
        /// Also open this output's stage in kiosk mode (`open-stage`).
        #[arg(long, value_name = "OUTPUT")]
        stage: Option<String>,
        /// With `--stage`: the top-left corner of the projector's display (`1920,0`).
        #[arg(long, value_name = "X,Y", value_parser = parse_position, requires = "stage")]
        stage_position: Option<(i32, i32)>,
        /// With `--stage`: the browser to use (Chromium, Chrome or Edge, found by default).
        #[arg(long, value_name = "PROGRAM", requires = "stage")]
        stage_browser: Option<PathBuf>,
        /// Write the files only, registering nothing (for a machine image being prepared).
        #[arg(long)]
        write_only: bool,
    },
    /// Undo `service install`.
    Uninstall {
        /// Remove the files only, telling systemd nothing.
        #[arg(long)]
        write_only: bool,
    },
}

/// Sources to choose from on the command line.
#[derive(Debug, Subcommand)]
pub enum SourceCommand {
    /// The built-in demo performers (the default).
    Demo {
        /// Seed of the demo's noise.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// The calm demo: six performers who stay on their slots (for rehearsing the
        /// dashboard).
        #[arg(long)]
        calm: bool,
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
    /// A Kinect for Windows v2 (Windows, with the Kinect for Windows SDK 2.0).
    Kinect2,
    /// An Azure Kinect, or an Orbbec Femto Bolt / Mega through Orbbec's K4A wrapper, with
    /// Microsoft's Body Tracking SDK.
    AzureKinect {
        /// Where body tracking runs: gpu, cpu, cuda, directml or tensorrt.
        #[arg(long, default_value = "gpu", value_parser = parse_processing)]
        processing: ProcessingMode,
        /// Which sensor, from 0.
        #[arg(long, default_value_t = 0)]
        device: u32,
    },
    /// The show's sensor nodes (`kehastus node` on each sensor PC), placed by the walk
    /// calibration and fused into one body per performer.
    Nodes,
    /// List every sensor backend: the libraries looked for and where, the devices found, and
    /// why a backend cannot be used. Then exit.
    Sensors,
    /// Convert a recording in another format into a take, then exit.
    Import {
        /// The recording.
        file: PathBuf,
        /// The take to write.
        #[arg(long, short)]
        output: PathBuf,
    },
    /// Export every performer of a take (or any recording `replay` reads) as a BVH file per
    /// slot, and with `--glb` as a model carrying the motion, solved with the show's
    /// calibration, tracking and filter; then exit.
    Export {
        /// The take or recording.
        take: PathBuf,
        /// The folder to write into (`<take>-slot<N>.bvh`, `<take>-slot<N>-<model>.glb`;
        /// existing files are never replaced).
        #[arg(long, short)]
        output: PathBuf,
        /// Also a `.glb` per performer of this model (a file, or a name in the show's model
        /// library) carrying the motion as a glTF animation.
        #[arg(long, value_name = "MODEL")]
        glb: Option<PathBuf>,
        /// Write only the `.glb` files.
        #[arg(long, requires = "glb")]
        no_bvh: bool,
    },
    /// Run as a sensor node: this PC's sensor (or the demo, or a take replayed) sent to the
    /// show's bridge over the LAN, signed with the show's node key; runs until stopped.
    Node {
        /// The node's name on the dashboard (lower-case letters, digits, `-`, `_`).
        #[arg(long)]
        name: String,
        /// The show's node key (64 hexadecimal digits, from the bridge).
        #[arg(long, env = "KEHASTUS_NODE_KEY")]
        key: String,
        /// This PC's sensor: `kinect2` (Windows, the Kinect for Windows SDK 2.0),
        /// `azure-kinect` (an Azure Kinect or Orbbec Femto; `--k4a-dir` as for the bridge) or
        /// `camera` (a webcam: open the node's camera page in a browser on this PC).
        #[arg(long, value_enum, conflicts_with = "take")]
        sensor: Option<NodeSensorArg>,
        /// With `--sensor azure-kinect`: where body tracking runs (gpu, cpu, cuda, directml,
        /// tensorrt).
        #[arg(long, default_value = "gpu", value_parser = parse_processing)]
        processing: ProcessingMode,
        /// With `--sensor azure-kinect`: which sensor, from 0.
        #[arg(long, default_value_t = 0)]
        device: u32,
        /// Replay this take (or any recording `replay` reads) in a loop instead of the demo.
        #[arg(long, value_name = "FILE")]
        take: Option<PathBuf>,
        /// The demo's seed, without `--take`.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// A Zenoh endpoint to listen on (`tcp/0.0.0.0:7447`); may be given more than once.
        #[arg(long, value_name = "ENDPOINT")]
        listen: Vec<String>,
        /// A Zenoh endpoint to call (`tcp/192.168.1.10:7447`); may be given more than once.
        #[arg(long, value_name = "ENDPOINT")]
        connect: Vec<String>,
        /// Do not look for the bridge by multicast (call it with `--connect`).
        #[arg(long)]
        no_scouting: bool,
        /// Replay the take in step with the clock (its position the time of day modulo its
        /// length): nodes replaying views of one show, on PCs whose clocks agree, show the
        /// same moment.
        #[arg(long, requires = "take")]
        in_step: bool,
        /// What the sensor that recorded the take saw, for the stage map: its horizontal field
        /// of view and range (`70.6,0.5,4.5`, a Kinect v2's, by default).
        #[arg(long, value_name = "FOV_DEG,NEAR_M,FAR_M", value_parser = parse_view)]
        view: Option<shared::nodes::SensorView>,
        /// With `--sensor camera`: the port of the node's camera page on this PC's localhost.
        #[arg(long, default_value_t = crate::node::DEFAULT_CAMERA_PAGE_PORT)]
        camera_port: u16,
        /// With `--sensor camera`: how the camera is mounted, `HEIGHT_M,TILT_DOWN_DEG,
        /// VERTICAL_FOV_DEG` (`1.1,5,50`, a webcam on a tripod at chest height, by default).
        #[arg(long, value_name = "HEIGHT_M,TILT_DEG,FOV_DEG", value_parser = parse_mount)]
        camera_mount: Option<shared::camera::CameraMount>,
    },
    /// Open the stage in a kiosk window (no bars; Chromium, Chrome or Edge) on the projector's
    /// display, once the bridge answers, and again if the browser crashes; runs until the
    /// browser is closed (Alt+F4) or Ctrl-C.
    OpenStage {
        /// The show's output to show.
        #[arg(long, default_value = shared::look::MAIN_OUTPUT)]
        output: String,
        /// The bridge (`http://192.168.1.10:8420`); by default this PC's, on `--port`.
        #[arg(long, value_name = "ADDRESS")]
        bridge: Option<crate::browser::kiosk::BridgeAddress>,
        /// The browser's program; by default the first Chromium, Chrome or Edge found.
        #[arg(long, value_name = "PROGRAM")]
        browser: Option<PathBuf>,
        /// The top-left corner of the projector's display on the desktop (`1920,0`).
        #[arg(long, value_name = "X,Y", value_parser = parse_position)]
        position: Option<(i32, i32)>,
        /// One more argument for the browser; may be given more than once.
        #[arg(long = "browser-arg", value_name = "ARG", allow_hyphen_values = true)]
        browser_args: Vec<String>,
    },
    /// Start the show with this user's session, so a show PC comes back after a power cut.
    Service {
        /// Install or uninstall.
        #[command(subcommand)]
        action: ServiceAction,
    },
    /// Render a take (or any recording `replay` reads) as a film: every frame drawn offscreen
    /// by the stage's renderer from the stage's camera, with the show's models, as PNGs in a new
    /// folder, and a video where ffmpeg is installed; then exit.
    Render {
        /// The take or recording.
        take: PathBuf,
        /// The folder for the frames (new or empty).
        #[arg(long, short)]
        output: PathBuf,
        /// One model for every slot (a file, or a name in the show's model library); by default
        /// each slot's model from the show.
        #[arg(long, value_name = "MODEL")]
        model: Option<PathBuf>,
        /// Width, pixels.
        #[arg(long, default_value_t = 1920)]
        width: u32,
        /// Height, pixels.
        #[arg(long, default_value_t = 1080)]
        height: u32,
        /// Frames a second.
        #[arg(long, default_value_t = 30)]
        fps: u32,
    },
}

impl SourceCommand {
    /// Whether this command runs the show (a source), rather than a tool that exits or a node.
    pub fn is_show(&self) -> bool {
        matches!(
            self,
            Self::Demo { .. }
                | Self::Replay { .. }
                | Self::Kinect2
                | Self::AzureKinect { .. }
                | Self::Nodes
        )
    }
}

impl Cli {
    /// Where the sensors' libraries are, as the command line says.
    pub fn sensor_options(&self) -> SensorOptions {
        SensorOptions {
            k4a: K4aOptions {
                dirs: self.k4a_dirs.clone(),
                layout: self.k4abt_version,
            },
            kinect2_dirs: self.kinect2_dirs.clone(),
        }
    }

    /// The configuration this command line asks for; `None` for `import`, `export`,
    /// `render` and `sensors`, which are not a show.
    pub fn into_config(self) -> Option<Config> {
        let sensors = self.sensor_options();
        let mut start_at_s = 0.0;
        let source = match self.source {
            None => None,
            Some(SourceCommand::Demo { calm: true, .. }) => Some(SourceChoice::CalmDemo),
            Some(SourceCommand::Demo { seed, calm: false }) => Some(SourceChoice::Demo { seed }),
            Some(SourceCommand::Replay {
                file,
                speed,
                looped,
                from,
            }) => {
                start_at_s = from.max(0.0) as f32;
                // Absolute, so the show still finds it after a restart from another folder.
                let path = std::path::absolute(&file).unwrap_or(file);
                Some(SourceChoice::File {
                    path: path.display().to_string(),
                    speed: speed as f32,
                    looped,
                })
            }
            Some(SourceCommand::Kinect2) => Some(SourceChoice::Kinect2),
            Some(SourceCommand::Nodes) => Some(SourceChoice::Nodes),
            Some(SourceCommand::AzureKinect { processing, device }) => {
                Some(SourceChoice::AzureKinect { processing, device })
            }
            Some(
                SourceCommand::Import { .. }
                | SourceCommand::Export { .. }
                | SourceCommand::Render { .. }
                | SourceCommand::Node { .. }
                | SourceCommand::OpenStage { .. }
                | SourceCommand::Service { .. }
                | SourceCommand::Sensors,
            ) => return None,
        };
        let open_stage = self.open_stage || (!self.no_browser && package_identity().is_some());
        Some(Config {
            open_stage,
            listen: SocketAddr::new(self.bind, self.port),
            www_dir: self.www.unwrap_or_else(default_www_dir),
            source,
            start_at_s,
            record: self.record,
            data_dir: self.data,
            sensors,
            allowed_hosts: self.allowed_hosts,
            nodes: crate::node::link::LinkOptions {
                listen: self.nodes_listen,
                connect: self.nodes_connect,
                scouting: !self.nodes_no_scouting,
            },
        })
    }
}

fn parse_processing(text: &str) -> Result<ProcessingMode, String> {
    ProcessingMode::ALL
        .into_iter()
        .find(|mode| mode.label().eq_ignore_ascii_case(text))
        .ok_or_else(|| format!("{text:?} is not one of gpu, cpu, cuda, directml, tensorrt"))
}

/// The pages: `www` in the current folder, or the checkout's beside the binary.
pub fn default_www_dir() -> PathBuf {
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

/// The package this program was unpacked from: the first line of the `PACKAGE` file beside it
/// (`cargo xtask dist` writes it), or `None` outside a package.
pub fn package_identity() -> Option<String> {
    use std::io::Read as _;
    let exe = std::env::current_exe().ok()?;
    let file = std::fs::File::open(exe.parent()?.join("PACKAGE")).ok()?;
    // One line is all it holds: a file grown past that is not read whole.
    let mut text = String::new();
    file.take(4096).read_to_string(&mut text).ok()?;
    text.lines()
        .next()
        .map(str::trim)
        .filter(|line| !line.is_empty())
        .map(str::to_owned)
}

impl Cli {
    /// The options a service starts the bridge with: these, every path made absolute (the
    /// service starts elsewhere), and no browser (the kiosk stage is its own).
    ///
    /// # Errors
    /// A path that is not valid Unicode (a task's or a unit's text could not carry it).
    pub fn service_bridge_args(&self) -> Result<Vec<String>, String> {
        let absolute = |path: &std::path::Path| -> Result<String, String> {
            let path = std::path::absolute(path).unwrap_or_else(|_| path.to_owned());
            path.to_str()
                .map(str::to_owned)
                .ok_or_else(|| format!("{} is not a Unicode path", path.display()))
        };
        let mut args = vec![
            "--bind".to_owned(),
            self.bind.to_string(),
            "--port".to_owned(),
            self.port.to_string(),
            "--data".to_owned(),
            absolute(&self.data)?,
            "--www".to_owned(),
            absolute(&self.www.clone().unwrap_or_else(default_www_dir))?,
            "--no-browser".to_owned(),
        ];
        if cfg!(windows) {
            args.push(crate::service::keep_running::FLAG.to_owned());
        }
        for dir in &self.k4a_dirs {
            args.extend(["--k4a-dir".to_owned(), absolute(dir)?]);
        }
        if let Some(layout) = self.k4abt_version {
            args.extend(["--k4abt-version".to_owned(), layout.label().to_owned()]);
        }
        for dir in &self.kinect2_dirs {
            args.extend(["--kinect2-dir".to_owned(), absolute(dir)?]);
        }
        for host in &self.allowed_hosts {
            args.extend(["--allow-host".to_owned(), host.clone()]);
        }
        for endpoint in &self.nodes_listen {
            args.extend(["--nodes-listen".to_owned(), endpoint.clone()]);
        }
        for endpoint in &self.nodes_connect {
            args.extend(["--nodes-connect".to_owned(), endpoint.clone()]);
        }
        if self.nodes_no_scouting {
            args.push("--nodes-no-scouting".to_owned());
        }
        Ok(args)
    }

    /// The options the service's kiosk stage starts with.
    ///
    /// # Errors
    /// As [`Cli::service_bridge_args`].
    pub fn service_stage_args(
        &self,
        output: &str,
        position: Option<(i32, i32)>,
        browser: Option<&std::path::Path>,
    ) -> Result<Vec<String>, String> {
        shared::names::validate_output_name(output)?;
        let data = std::path::absolute(&self.data).unwrap_or_else(|_| self.data.clone());
        let mut args = vec![
            "--port".to_owned(),
            self.port.to_string(),
            "--data".to_owned(),
            data.to_str()
                .ok_or_else(|| format!("{} is not a Unicode path", data.display()))?
                .to_owned(),
            "open-stage".to_owned(),
            "--output".to_owned(),
            output.to_owned(),
        ];
        if let Some((x, y)) = position {
            args.extend(["--position".to_owned(), format!("{x},{y}")]);
        }
        if let Some(browser) = browser {
            args.extend([
                "--browser".to_owned(),
                browser
                    .to_str()
                    .ok_or_else(|| format!("{} is not a Unicode path", browser.display()))?
                    .to_owned(),
            ]);
        }
        Ok(args)
    }
}

fn parse_position(text: &str) -> Result<(i32, i32), String> {
    let (x, y) = text
        .split_once(',')
        .ok_or_else(|| format!("{text}: a position is X,Y in pixels (1920,0)"))?;
    let number = |part: &str| {
        part.trim()
            .parse::<i32>()
            .ok()
            .filter(|n| n.unsigned_abs() <= 100_000)
            .ok_or_else(|| format!("{text}: a position is X,Y in whole pixels (1920,0)"))
    };
    Ok((number(x)?, number(y)?))
}

/// The sensors a node runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum NodeSensorArg {
    /// A Kinect for Windows v2.
    Kinect2,
    /// An Azure Kinect or Orbbec Femto.
    AzureKinect,
    /// A webcam, through the node's own camera page.
    Camera,
}

/// Three numbers from `A,B,C`; `Err` says what they are (`what`) when there are not three.
fn three_numbers(text: &str, what: &str) -> Result<[f32; 3], String> {
    let numbers: Vec<f32> = text
        .split(',')
        .map(|n| {
            n.trim()
                .parse::<f32>()
                .map_err(|err| format!("{n:?}: {err}"))
        })
        .collect::<Result<_, _>>()?;
    <[f32; 3]>::try_from(numbers).map_err(|_| format!("three numbers: {what}"))
}

/// A camera's mount from `HEIGHT_M,TILT_DOWN_DEG,VERTICAL_FOV_DEG`.
fn parse_mount(text: &str) -> Result<shared::camera::CameraMount, String> {
    let [height_m, tilt_down_deg, vertical_fov_deg] = three_numbers(
        text,
        "the lens's height in metres, how far it looks down in degrees, and the picture's \
         vertical field of view in degrees (1.1,5,50)",
    )?;
    let mount = shared::camera::CameraMount {
        height_m,
        tilt_down_deg,
        vertical_fov_deg,
    };
    mount.validate()?;
    Ok(mount)
}

/// A replayed sensor's view from `FOV_DEG,NEAR_M,FAR_M`.
fn parse_view(text: &str) -> Result<shared::nodes::SensorView, String> {
    let [fov_deg, near_m, far_m] = three_numbers(
        text,
        "the field of view in degrees, the nearest and farthest metres (70.6,0.5,4.5)",
    )?;
    let view = shared::nodes::SensorView {
        kind: shared::nodes::NodeSensor::Replay,
        fov_deg,
        near_m,
        far_m,
    };
    view.check()?;
    Ok(view)
}
