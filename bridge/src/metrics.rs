//! `GET /metrics`: the bridge's figures in Prometheus' text format (version 0.0.4), for a
//! Prometheus or Grafana on the theatre's network to watch a run. Pure: it renders a
//! [`Snapshot`] the server takes.
//!
//! Counters end in `_total`; everything else is a gauge. Labels that come from people (client
//! names) are escaped as the format asks.

use std::fmt::Write as _;

use shared::protocol::BridgeStatus;
use shared::source::SourceState;

use crate::show::SaveFigures;

/// One output's running totals.
#[derive(Clone, Debug)]
pub struct OutputTotals {
    /// Its name ("VMC").
    pub name: String,
    /// Packets sent (for cues: applied) since the bridge started.
    pub packets: u64,
    /// Errors since the bridge started.
    pub errors: u64,
}

/// What `/metrics` shows.
#[derive(Clone, Debug)]
pub struct Snapshot {
    /// The status a dashboard gets.
    pub status: BridgeStatus,
    /// Frames the pipeline produced since the bridge started.
    pub frames_out: u64,
    /// Each output's totals.
    pub outputs: Vec<OutputTotals>,
    /// The show file's saves.
    pub saves: SaveFigures,
    /// What the door let in and refused.
    pub door: crate::door::DoorFigures,
    /// The addresses the door's reserve is for.
    pub trusted_addresses: usize,
}

/// A label value escaped for the text format (backslash, double quote, line feed).
fn label(value: &str) -> String {
    value
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('\n', "\\n")
}

/// A float as the format writes it (`+Inf`, `-Inf`, `NaN` spelled out).
fn number(value: f64) -> String {
    if value.is_nan() {
        "NaN".to_owned()
    } else if value == f64::INFINITY {
        "+Inf".to_owned()
    } else if value == f64::NEG_INFINITY {
        "-Inf".to_owned()
    } else {
        format!("{value}")
    }
}

/// The text to serve.
#[expect(
    clippy::too_many_lines,
    reason = "one family after another, as the format lists them: split, it reads worse"
)]
pub fn render(snapshot: &Snapshot) -> String {
    let mut out = String::with_capacity(4096);
    let mut family = |name: &str, kind: &str, help: &str, samples: &[(String, f64)]| {
        // Writing into a String cannot fail.
        let _ = writeln!(out, "# HELP {name} {help}");
        let _ = writeln!(out, "# TYPE {name} {kind}");
        for (labels, value) in samples {
            let _ = writeln!(out, "{name}{labels} {}", number(*value));
        }
    };
    let status = &snapshot.status;
    let plain = |value: f64| vec![(String::new(), value)];
    family(
        "kehastus_frames_in_total",
        "counter",
        "Frames the running source delivered since it was chosen.",
        &plain(status.source.frames as f64),
    );
    family(
        "kehastus_frames_out_total",
        "counter",
        "Frames the pipeline produced since the bridge started.",
        &plain(snapshot.frames_out as f64),
    );
    family(
        "kehastus_source_frames_per_second",
        "gauge",
        "Frames the source delivered over the last second.",
        &plain(f64::from(status.source_frames_per_s)),
    );
    family(
        "kehastus_source_running",
        "gauge",
        "1 while the source delivers frames, 0 while it starts, retries or has ended.",
        &plain(f64::from(u8::from(matches!(
            status.source.state,
            SourceState::Running
        )))),
    );
    family(
        "kehastus_source_restarts_total",
        "counter",
        "How often the running source failed and was opened again.",
        &plain(f64::from(status.source.restarts)),
    );
    family(
        "kehastus_newest_frame_age_seconds",
        "gauge",
        "Age of the newest frame.",
        &plain(f64::from(status.newest_frame_age_ms) / 1e3),
    );
    family(
        "kehastus_uptime_seconds",
        "gauge",
        "Seconds since the bridge started.",
        &plain(f64::from(status.uptime_s)),
    );
    family(
        "kehastus_clients",
        "gauge",
        "Clients connected.",
        &plain(f64::from(status.clients_total)),
    );
    let clients: Vec<(String, f64)> = status
        .clients
        .iter()
        .map(|c| {
            (
                format!(
                    "{{id=\"{}\",role=\"{}\",name=\"{}\"}}",
                    c.id,
                    c.role.name(),
                    label(&c.name)
                ),
                c.frames_skipped as f64,
            )
        })
        .collect();
    family(
        "kehastus_client_frames_skipped_total",
        "counter",
        "Frames a client skipped because it read slower than the sensor.",
        &clients,
    );
    let per_output = |get: fn(&OutputTotals) -> u64| -> Vec<(String, f64)> {
        snapshot
            .outputs
            .iter()
            .map(|o| (format!("{{output=\"{}\"}}", label(&o.name)), get(o) as f64))
            .collect()
    };
    family(
        "kehastus_output_packets_total",
        "counter",
        "Packets each output sent (for OSC cues: cues applied), counted each second.",
        &per_output(|o| o.packets),
    );
    family(
        "kehastus_output_errors_total",
        "counter",
        "Packets each output could not send (for OSC cues: refused or ignored).",
        &per_output(|o| o.errors),
    );
    let enabled: Vec<(String, f64)> = status
        .outputs
        .iter()
        .map(|o| {
            (
                format!("{{output=\"{}\"}}", label(&o.name)),
                f64::from(u8::from(o.enabled)),
            )
        })
        .collect();
    family(
        "kehastus_output_enabled",
        "gauge",
        "1 for an output the operator turned on.",
        &enabled,
    );
    let door = snapshot.door;
    family(
        "kehastus_connections_open",
        "gauge",
        "TCP connections open, the reserve for token holders and stages included.",
        &plain(door.open as f64),
    );
    family(
        "kehastus_connections_open_in_reserve",
        "gauge",
        "Connections open in the part kept for token holders and stages.",
        &plain(door.open_in_reserve as f64),
    );
    family(
        "kehastus_connections_refused_total",
        "counter",
        "Connections refused at the door: it was full, or their address had its most.",
        &[
            ("{reason=\"full\"}".to_owned(), door.refused_full as f64),
            (
                "{reason=\"per_address\"}".to_owned(),
                door.refused_per_address as f64,
            ),
        ],
    );
    family(
        "kehastus_connections_reserve_admitted_total",
        "counter",
        "Connections let into the reserve because everyone else had filled the rest.",
        &plain(door.reserve_admitted as f64),
    );
    family(
        "kehastus_connections_timed_out_total",
        "counter",
        "Connections closed because a request's headers did not come within 5 s (a slow \
         request, or an idle keep-alive connection).",
        &plain(door.timed_out as f64),
    );
    family(
        "kehastus_trusted_addresses",
        "gauge",
        "Addresses the reserve is for: token holders and stage pages seen.",
        &plain(snapshot.trusted_addresses as f64),
    );
    family(
        "kehastus_commands_refused_total",
        "counter",
        "Commands refused: without the token, or not possible in the show as it is.",
        &plain(status.door.commands_refused as f64),
    );
    let saves = snapshot.saves;
    family(
        "kehastus_show_saves_total",
        "counter",
        "Saves of the show file (each change is saved before it is answered).",
        &plain(saves.saves as f64),
    );
    family(
        "kehastus_show_save_failures_total",
        "counter",
        "Saves of the show file that failed (a full disk).",
        &plain(saves.failures as f64),
    );
    family(
        "kehastus_show_save_last_seconds",
        "gauge",
        "How long the last save of the show file took.",
        &plain(saves.last_micros as f64 / 1e6),
    );
    family(
        "kehastus_show_save_max_seconds",
        "gauge",
        "The longest save of the show file since the bridge started.",
        &plain(saves.max_micros as f64 / 1e6),
    );
    if let Some(filter) = status.filter {
        family(
            "kehastus_filter_raw_jitter_meters",
            "gauge",
            "Frame-to-frame jitter of the raw joints over the last second (RMS second difference).",
            &plain(f64::from(filter.raw_jitter_mm) / 1e3),
        );
        family(
            "kehastus_filter_jitter_meters",
            "gauge",
            "The same after the filter.",
            &plain(f64::from(filter.jitter_mm) / 1e3),
        );
        family(
            "kehastus_filter_lag_seconds",
            "gauge",
            "How far the filtered joints trail the raw ones while they move.",
            &plain(f64::from(filter.lag_ms) / 1e3),
        );
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_from_people_are_escaped_and_odd_numbers_spelled() {
        assert_eq!(label("iPad \"2\"\\\nx"), "iPad \\\"2\\\"\\\\\\nx");
        assert_eq!(number(f64::INFINITY), "+Inf");
        assert_eq!(number(f64::NAN), "NaN");
        assert_eq!(number(0.25), "0.25");
    }
}
