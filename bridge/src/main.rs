//! `kehastus`: runs the bridge and tells the user where to point the projector and the tablet.

use std::net::IpAddr;

use anyhow::Context as _;
use clap::Parser as _;

#[tokio::main]
async fn main() {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env()
                .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info")),
        )
        .init();
    if let Err(err) = run().await {
        eprintln!("kehastus: {err:#}");
        std::process::exit(1);
    }
}

async fn run() -> anyhow::Result<()> {
    let cli = bridge::config::Cli::parse();
    if cli.keep_running
        && cli
            .source
            .as_ref()
            .is_none_or(bridge::config::SourceCommand::is_show)
    {
        let exe = std::env::current_exe().context("cannot tell where this program is")?;
        let stop = async {
            tokio::signal::ctrl_c().await.ok();
        };
        return bridge::service::keep_running::supervise(
            &exe,
            &bridge::service::keep_running::child_args(),
            stop,
        )
        .await
        .with_context(|| format!("cannot start {}", exe.display()));
    }
    match &cli.source {
        Some(bridge::config::SourceCommand::Import { file, output }) => {
            return import(file, output);
        }
        Some(bridge::config::SourceCommand::Export {
            take,
            output,
            glb,
            no_bvh,
        }) => {
            return export(take, output, glb.as_deref(), *no_bvh, &cli.data);
        }
        Some(bridge::config::SourceCommand::Render {
            take,
            output,
            model,
            width,
            height,
            fps,
        }) => {
            return render(
                take,
                output,
                model.as_deref(),
                (*width, *height, *fps),
                &cli.data,
            )
            .await;
        }
        #[cfg(not(feature = "nodes"))]
        Some(bridge::config::SourceCommand::Node { .. }) => {
            anyhow::bail!(
                "this kehastus was built without sensor nodes: `cargo xtask show -- node …` \
                 builds them (or use a package of `cargo xtask dist`)"
            );
        }
        #[cfg(feature = "nodes")]
        Some(bridge::config::SourceCommand::Node { .. }) => return run_node(&cli).await,
        Some(bridge::config::SourceCommand::OpenStage {
            output,
            bridge: address,
            browser,
            position,
            browser_args,
        }) => {
            let browser = match browser {
                Some(browser) => browser.clone(),
                None => bridge::browser::find::find_browser()?,
            };
            let options = bridge::browser::kiosk::KioskOptions {
                bridge: address
                    .clone()
                    .unwrap_or_else(|| bridge::browser::kiosk::BridgeAddress {
                        host: "localhost".to_owned(),
                        port: cli.port,
                    }),
                output: output.clone(),
                browser,
                profile_dir: std::path::absolute(cli.data.join("stage-browser").join(output))
                    .unwrap_or_else(|_| cli.data.join("stage-browser").join(output)),
                position: *position,
                extra_args: browser_args.clone(),
            };
            let stop = async {
                tokio::signal::ctrl_c().await.ok();
            };
            return Ok(bridge::browser::kiosk::run(&options, stop).await?);
        }
        Some(bridge::config::SourceCommand::Service { action }) => return service(&cli, action),
        Some(bridge::config::SourceCommand::Sensors) => {
            let probes = bridge::source::probe::probe_all(&cli.sensor_options(), None, true);
            print!("{}", bridge::source::probe::describe(&probes));
            return Ok(());
        }
        _ => {}
    }
    let Some(config) = cli.into_config() else {
        return Ok(());
    };
    // Checked here, once: a source the show file could not hold would set the show aside at
    // the next start.
    if let Some(source) = &config.source {
        source
            .validate()
            .map_err(|reason| anyhow::anyhow!("{reason}"))?;
    }
    if !config.www_dir.join("pkg").is_dir() {
        tracing::warn!(
            "{} has no pkg/ folder: the pages will not load. Build them with `cargo xtask web`.",
            config.www_dir.display()
        );
    }
    if let Some(package) = bridge::config::package_identity() {
        println!("{package}");
    }
    let bridge = bridge::start(config.clone()).await?;
    let addr = bridge.local_addr();
    print_urls(addr.ip(), addr.port(), bridge.token());
    if config.open_stage {
        let url = match addr.ip() {
            ip if ip.is_unspecified() => format!("http://localhost:{}/", addr.port()),
            IpAddr::V6(v6) => format!("http://[{v6}]:{}/", addr.port()),
            IpAddr::V4(v4) => format!("http://{v4}:{}/", addr.port()),
        };
        match bridge::browser::open_default(&url) {
            Ok(()) => println!("Opening the stage in the browser ({url})."),
            // Said, not fatal: the show runs, and the addresses are printed above.
            Err(why) => println!("Could not open a browser on the stage ({why}): open {url}."),
        }
    }
    tokio::select! {
        result = bridge.wait() => result,
        signal = tokio::signal::ctrl_c() => {
            signal.context("could not wait for Ctrl-C")?;
            println!("Stopping.");
            Ok(())
        }
    }
}

/// `kehastus service install|uninstall`.
fn service(
    cli: &bridge::config::Cli,
    action: &bridge::config::ServiceAction,
) -> anyhow::Result<()> {
    use bridge::config::ServiceAction;
    let report = match action {
        ServiceAction::Install {
            stage,
            stage_position,
            stage_browser,
            write_only,
        } => {
            let exe = std::env::current_exe().context("cannot tell where this program is")?;
            let data = std::path::absolute(&cli.data).unwrap_or_else(|_| cli.data.clone());
            let plan = bridge::service::ServicePlan {
                exe,
                working_dir: data
                    .parent()
                    .map_or_else(|| data.clone(), std::path::Path::to_path_buf),
                bridge_args: cli
                    .service_bridge_args()
                    .map_err(|why| anyhow::anyhow!("{why}"))?,
                stage_args: stage
                    .as_deref()
                    .map(|output| {
                        cli.service_stage_args(output, *stage_position, stage_browser.as_deref())
                    })
                    .transpose()
                    .map_err(|why| anyhow::anyhow!("{why}"))?,
            };
            bridge::service::install(&plan, *write_only)?
        }
        ServiceAction::Uninstall { write_only } => bridge::service::uninstall(*write_only)?,
    };
    for file in &report.files {
        println!("  {}", file.display());
    }
    for note in &report.notes {
        println!("{note}");
    }
    Ok(())
}

fn import(file: &std::path::Path, output: &std::path::Path) -> anyhow::Result<()> {
    if output.exists() {
        anyhow::bail!(
            "{} exists already; takes are never overwritten",
            output.display()
        );
    }
    let frames = bridge::take::load_any(file)
        .with_context(|| format!("cannot import {}", file.display()))?;
    bridge::take::write(output, &frames)
        .with_context(|| format!("cannot write {}", output.display()))?;
    let bodies: usize = frames.iter().map(|f| f.bodies.len()).sum();
    println!(
        "Imported {} frames ({bodies} bodies) from {} into {}.",
        frames.len(),
        file.display(),
        output.display()
    );
    Ok(())
}

/// The show in `data`, or a new one (said on the terminal either way).
fn load_show(data: &bridge::show::DataDir) -> anyhow::Result<shared::show::ShowState> {
    let show_file = bridge::show::store::ShowFile::new(data.show_file());
    Ok(match show_file.load()? {
        Some(saved) => {
            println!(
                "Using the show's settings in {}.",
                show_file.path().display()
            );
            saved.show
        }
        None => {
            println!(
                "No show in {}: the default calibration, tracking, filter and models.",
                data.0.display()
            );
            shared::show::ShowState::default()
        }
    })
}

/// A model named on the command line: a file, else a name in the show's model library; its
/// name (without extension) and bytes.
fn read_model(
    model: &std::path::Path,
    data: &bridge::show::DataDir,
) -> anyhow::Result<(String, Vec<u8>)> {
    let path = if model.is_file() {
        model.to_owned()
    } else {
        data.models().join(model)
    };
    let bytes = std::fs::read(&path)
        .with_context(|| format!("cannot read the model {}", model.display()))?;
    let name = path
        .file_stem()
        .map_or_else(|| "model".to_owned(), |s| s.to_string_lossy().into_owned());
    Ok((name, bytes))
}

#[cfg(feature = "film")]
async fn render(
    take: &std::path::Path,
    out_dir: &std::path::Path,
    model: Option<&std::path::Path>,
    (width, height, fps): (u32, u32, u32),
    data: &std::path::Path,
) -> anyhow::Result<()> {
    let data_dir = bridge::show::DataDir(data.to_owned());
    let show = load_show(&data_dir)?;
    let settings = bridge::film::FilmSettings {
        width,
        height,
        fps,
        model: model.map(|m| read_model(m, &data_dir)).transpose()?,
        models_dir: data_dir.models(),
        sets_dir: data_dir.sets(),
    };
    let film = bridge::film::render(take, &show, &settings, out_dir, |done, total| {
        eprint!("\rframe {done} of {total}");
    })
    .await
    .with_context(|| format!("cannot render {}", take.display()))?;
    eprintln!();
    println!(
        "{} frames of {width}×{height} at {fps} frames/s in {} (drawn on {}).",
        film.frames.len(),
        out_dir.display(),
        film.adapter
    );
    match (&film.video, &film.no_video) {
        (Some(video), _) => println!("Video: {}", video.display()),
        (None, Some(why)) => println!("No video: {why}."),
        (None, None) => {}
    }
    Ok(())
}

#[cfg(not(feature = "film"))]
async fn render(
    _take: &std::path::Path,
    _out_dir: &std::path::Path,
    _model: Option<&std::path::Path>,
    _size: (u32, u32, u32),
    _data: &std::path::Path,
) -> anyhow::Result<()> {
    anyhow::bail!("this kehastus was built without films: build it with --features film")
}

fn export(
    take: &std::path::Path,
    out_dir: &std::path::Path,
    glb: Option<&std::path::Path>,
    no_bvh: bool,
    data: &std::path::Path,
) -> anyhow::Result<()> {
    let data_dir = bridge::show::DataDir(data.to_owned());
    let mut formats = Vec::new();
    if !no_bvh {
        formats.push(bridge::export::Format::Bvh);
    }
    if let Some(model) = glb {
        let (model_name, model) = read_model(model, &data_dir)?;
        formats.push(bridge::export::Format::Glb { model_name, model });
    }
    let show = load_show(&data_dir)?;
    let written = bridge::export::export(take, &show, out_dir, &formats)
        .with_context(|| format!("cannot export {}", take.display()))?;
    for file in &written {
        println!(
            "Slot {}: {} frames at {:.2} frames/s (seen in {}) → {}",
            file.slot + 1,
            file.frames,
            1.0 / file.frame_time_s,
            file.seen_frames,
            file.path.display()
        );
        if !file.unseen.is_empty() {
            let names: Vec<&str> = file.unseen.iter().map(|b| b.unity_name()).collect();
            println!(
                "  never seen, so sized as the default mannequin's: {}",
                names.join(", ")
            );
        }
    }
    Ok(())
}

fn print_urls(ip: IpAddr, port: u16, token: &str) {
    let mut hosts: Vec<String> = Vec::new();
    if ip.is_unspecified() {
        println!(
            "Kehastus is listening on all interfaces, port {port} (anyone on this network can watch)."
        );
        hosts.push("localhost".to_owned());
        for iface in if_addrs::get_if_addrs().unwrap_or_default() {
            let addr = iface.ip();
            if !addr.is_loopback() && addr.is_ipv4() {
                hosts.push(addr.to_string());
            }
        }
    } else {
        println!("Kehastus is listening on {ip}, port {port}.");
        hosts.push(match ip {
            IpAddr::V6(v6) => format!("[{v6}]"),
            IpAddr::V4(v4) => v4.to_string(),
        });
    }
    for host in &hosts {
        println!("  stage:    http://{host}:{port}/");
        println!("  operator: http://{host}:{port}/operator?token={token}");
    }
    // Browsers give cameras only to https:// pages and to localhost.
    println!("  a webcam on this machine: http://localhost:{port}/camera?token={token}");
    // The tablet is on the LAN, so the QR code carries the first LAN address, not localhost.
    let Some(lan) = hosts.iter().find(|h| *h != "localhost").or(hosts.first()) else {
        return;
    };
    let operator = format!("http://{lan}:{port}/operator?token={token}");
    match qr_text(&operator) {
        Some(qr) => println!("Scan with the operator's tablet ({operator}):\n{qr}"),
        None => println!("(the operator address is too long for a QR code)"),
    }
    println!("Anyone with the operator address can run the show; viewers need no token.");
}

/// A QR code drawn with half-block characters, two modules per character row.
fn qr_text(text: &str) -> Option<String> {
    let code = qrcode::QrCode::new(text.as_bytes()).ok()?;
    Some(
        code.render::<qrcode::render::unicode::Dense1x2>()
            .dark_color(qrcode::render::unicode::Dense1x2::Light)
            .light_color(qrcode::render::unicode::Dense1x2::Dark)
            .quiet_zone(true)
            .build(),
    )
}

/// `kehastus node`: this PC's sensor sent to the show's bridge until Ctrl-C.
#[cfg(feature = "nodes")]
async fn run_node(cli: &bridge::config::Cli) -> anyhow::Result<()> {
    use bridge::config::NodeSensorArg;
    use shared::nodes::NodeSensor;
    use shared::source::SourceChoice;
    let Some(bridge::config::SourceCommand::Node {
        name,
        key,
        sensor,
        processing,
        device,
        take,
        seed,
        listen,
        connect,
        no_scouting,
        in_step,
        view,
        camera_port,
        camera_mount,
    }) = &cli.source
    else {
        anyhow::bail!("not a node");
    };
    let (source, kind) = match (take, sensor) {
        (Some(take), _) => (
            SourceChoice::File {
                path: std::path::absolute(take)
                    .unwrap_or_else(|_| take.clone())
                    .display()
                    .to_string(),
                speed: 1.0,
                looped: true,
            },
            NodeSensor::Replay,
        ),
        (None, Some(NodeSensorArg::Kinect2)) => (SourceChoice::Kinect2, NodeSensor::KinectV2),
        (None, Some(NodeSensorArg::AzureKinect)) => (
            SourceChoice::AzureKinect {
                processing: *processing,
                device: *device,
            },
            NodeSensor::AzureKinect,
        ),
        (None, Some(NodeSensorArg::Camera)) => (
            SourceChoice::Cameras {
                mount: camera_mount.unwrap_or_default(),
                slots: Default::default(),
            },
            NodeSensor::Camera,
        ),
        (None, None) => (SourceChoice::Demo { seed: *seed }, NodeSensor::Replay),
    };
    // The sensor's own figures unless told otherwise (a replay: what recorded it).
    let view = view.map_or(kind.typical_view(), |view| shared::nodes::SensorView {
        kind,
        ..view
    });
    let options = bridge::node::publish::NodeOptions {
        name: name.clone(),
        source,
        takes_dir: cli.data.join("takes"),
        key: bridge::node::wire::NodeKey::from_hex(key).map_err(|why| anyhow::anyhow!("{why}"))?,
        link: bridge::node::link::LinkOptions {
            listen: listen.clone(),
            connect: connect.clone(),
            scouting: !no_scouting,
        },
        in_step: *in_step,
        view,
        sensors: cli.sensor_options(),
        camera_page: Some((
            std::net::SocketAddr::from(([127, 0, 0, 1], *camera_port)),
            cli.www
                .clone()
                .unwrap_or_else(bridge::config::default_www_dir),
        )),
    };
    let stop = async {
        tokio::signal::ctrl_c().await.ok();
    };
    bridge::node::publish::run(options, stop)
        .await
        .map_err(|why| anyhow::anyhow!("{why}"))
}
