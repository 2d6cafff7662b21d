//! What sensors this machine has: for each backend, the libraries looked for and where, the
//! devices found, and why a backend cannot be used. `kehastus sensors` prints it; the dashboard
//! shows its summary.

use shared::said;
use shared::source::{SensorKind, SensorReport};

use super::k4abt::ffi::{Device, K4a, K4abt, k4a_names, k4abt_names};
use super::{BackendProbe, SensorOptions};

/// Looks for every backend. `running` is a kind whose device is open right now: its devices
/// are not opened again (they would be busy), it is reported as in use. `thorough` also opens a
/// Kinect v2 to see whether one is plugged in (it lights up for a moment: the dashboard's
/// periodic look does not).
pub fn probe_all(
    options: &SensorOptions,
    running: Option<SensorKind>,
    thorough: bool,
) -> Vec<BackendProbe> {
    vec![
        probe_kinect2(options, running == Some(SensorKind::Kinect2), thorough),
        probe_k4a(options, running == Some(SensorKind::AzureKinect)),
    ]
}

/// How often the dashboard's list of sensors is refreshed.
const PROBE_EVERY: std::time::Duration = std::time::Duration::from_secs(10);

/// Looks for sensors now and every ten seconds on a named thread, until `shutdown`; the latest
/// summaries come on the returned channel.
pub fn spawn_prober(
    options: SensorOptions,
    show: tokio::sync::watch::Receiver<std::sync::Arc<shared::show::ShowState>>,
    shutdown: tokio::sync::watch::Receiver<bool>,
) -> std::io::Result<tokio::sync::watch::Receiver<Vec<SensorReport>>> {
    let (reports, receiver) = tokio::sync::watch::channel(Vec::new());
    std::thread::Builder::new()
        .name("sensor-probe".to_owned())
        .spawn(move || {
            loop {
                let running = match show.borrow().source {
                    shared::source::SourceChoice::Kinect2 => Some(SensorKind::Kinect2),
                    shared::source::SourceChoice::AzureKinect { .. } => {
                        Some(SensorKind::AzureKinect)
                    }
                    _ => None,
                };
                let found: Vec<SensorReport> = probe_all(&options, running, false)
                    .iter()
                    .map(BackendProbe::report)
                    .collect();
                reports.send_if_modified(|old| {
                    let changed = *old != found;
                    *old = found;
                    changed
                });
                let until = std::time::Instant::now() + PROBE_EVERY;
                while std::time::Instant::now() < until {
                    if *shutdown.borrow() || reports.is_closed() {
                        return;
                    }
                    std::thread::sleep(std::time::Duration::from_millis(100));
                }
            }
        })?;
    Ok(receiver)
}

fn probe_k4a(options: &SensorOptions, in_use: bool) -> BackendProbe {
    let dirs = options.k4a.search_dirs();
    let looked = format!(
        "looked for {} and {} in {} and the system's library path",
        k4a_names().join(" / "),
        k4abt_names().join(" / "),
        dirs.iter()
            .map(|d| d.display().to_string())
            .collect::<Vec<_>>()
            .join(", ")
    );
    let mut probe = BackendProbe {
        kind: SensorKind::AzureKinect,
        lines: vec![looked],
        devices: Vec::new(),
        runnable: false,
        available: false,
        summary: said!("bridge-sensor-not-looked-for"),
    };
    let k4a = match K4a::load(&dirs) {
        Ok(k4a) => k4a,
        Err(err) => {
            probe.lines.push(format!("sensor SDK: {err}"));
            probe.summary = said!("bridge-azure-not-installed");
            return probe;
        }
    };
    probe
        .lines
        .push(format!("sensor SDK: {}", k4a.path.display()));
    match K4abt::load(&dirs, options.k4a.layout) {
        Ok((k4abt, because)) => probe.lines.push(format!(
            "body tracking SDK {}: {} ({because})",
            k4abt.layout.label(),
            k4abt.path.display()
        )),
        Err(err) => {
            probe.lines.push(format!("body tracking SDK: {err}"));
            probe.summary = said!("bridge-body-tracking-unusable", why = err.to_string());
            return probe;
        }
    }
    probe.runnable = true;
    let count = k4a.installed_count();
    if in_use {
        probe
            .lines
            .push(format!("{count} device(s), one in use by the show"));
    } else {
        for index in 0..count {
            let device = match Device::open(&k4a, index) {
                Ok(device) => device
                    .serial()
                    .unwrap_or_else(|| "no serial number".to_owned()),
                Err(err) => err,
            };
            probe.devices.push(format!("#{index}: {device}"));
        }
        probe.lines.push(match count {
            0 => "no device plugged in".to_owned(),
            _ => format!("devices: {}", probe.devices.join(", ")),
        });
    }
    probe.available = count > 0;
    probe.summary = match count {
        0 => said!("bridge-azure-no-device"),
        n => said!("bridge-sensors-found", count = n),
    };
    probe
}

#[cfg(windows)]
fn probe_kinect2(options: &SensorOptions, in_use: bool, thorough: bool) -> BackendProbe {
    super::kinect2::probe(&options.kinect2_dirs, in_use, thorough)
}

#[cfg(not(windows))]
fn probe_kinect2(_options: &SensorOptions, _in_use: bool, _thorough: bool) -> BackendProbe {
    let why = said!("bridge-kinect2-windows-only");
    BackendProbe {
        kind: SensorKind::Kinect2,
        lines: vec![format!("not looked for: {why} (Kinect20.dll)")],
        devices: Vec::new(),
        runnable: false,
        available: false,
        summary: why,
    }
}

/// The probe as text, as `kehastus sensors` prints it.
pub fn describe(probes: &[BackendProbe]) -> String {
    let mut text = String::new();
    for probe in probes {
        let name = match probe.kind {
            SensorKind::Kinect2 => "Kinect v2 (kinect2)",
            SensorKind::AzureKinect => "Azure Kinect / Orbbec Femto (k4abt)",
        };
        let verdict = if probe.available {
            "available"
        } else {
            "unavailable"
        };
        text.push_str(&format!("{name}: {verdict}: {}\n", probe.summary));
        for line in &probe.lines {
            text.push_str(&format!("  {line}\n"));
        }
    }
    text
}
