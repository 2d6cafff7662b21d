//! The bridge's outputs besides the stage's WebSocket stream: what the operator sets (part of
//! the show state) and how each output is doing (part of the bridge's status).

use std::net::SocketAddr;

use serde::{Deserialize, Serialize};

use crate::SLOT_COUNT;

/// The port a VMC receiver (VSeeFace, Warudo, VNyan, VMagicMirror) listens on by default.
pub const VMC_DEFAULT_PORT: u16 = 39539;

/// The port NI mate sends to by default, which its receivers (Vuo, Isadora, Blender add-ons,
/// Godot) listen on.
pub const NI_MATE_DEFAULT_PORT: u16 = 7000;

/// Every output's settings.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputSettings {
    /// The Virtual Motion Capture protocol (OSC over UDP).
    pub vmc: VmcSettings,
    /// Joints as plain OSC, for TouchDesigner, Isadora, Vuo, Max (shows saved before there was
    /// one send none).
    #[serde(default)]
    pub osc: OscOutSettings,
}

impl OutputSettings {
    /// Checks every output's settings.
    pub fn validate(&self) -> Result<(), String> {
        self.vmc.validate()?;
        self.osc.validate()
    }
}

/// How joints are laid out in OSC messages.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum OscProfile {
    /// NI mate's "Basic" format, which Vuo, Isadora and the NI mate add-ons read: per performer
    /// 15 joints, one message each named like `Left_Hand` (slot 1) or `Left_Hand_2` (slot 2…),
    /// three floats, in the sensor-style axes NI mate sends; `/NI_mate_sync` ends each frame.
    #[default]
    NiMate,
    /// One float per address, `/p1/hand_l/tx`, for TouchDesigner's OSC In CHOP (a channel
    /// each): every joint of every performer in stage space, and `/p1/tracked`.
    Flat,
}

impl OscProfile {
    /// Both, for the dashboard.
    pub const ALL: [Self; 2] = [Self::NiMate, Self::Flat];

    /// Its name for people.
    pub fn label(self) -> &'static str {
        match self {
            Self::NiMate => "NI mate (Vuo, Isadora)",
            Self::Flat => "flat (TouchDesigner)",
        }
    }
}

/// OSC out: every performer's joints to one receiver.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OscOutSettings {
    /// Sending at all.
    pub enabled: bool,
    /// Where to (none: nothing is sent).
    pub target: Option<SocketAddr>,
    /// How the messages look.
    pub profile: OscProfile,
    /// At most this many frames a second (1..=120).
    pub max_rate_hz: u16,
}

impl Default for OscOutSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            target: None,
            profile: OscProfile::NiMate,
            max_rate_hz: 60,
        }
    }
}

impl OscOutSettings {
    /// Checks the rate and the target.
    pub fn validate(&self) -> Result<(), String> {
        if !VmcSettings::RATES_HZ.contains(&self.max_rate_hz) {
            return Err(format!(
                "OSC at {} frames a second: choose {} to {}",
                self.max_rate_hz,
                VmcSettings::RATES_HZ.start(),
                VmcSettings::RATES_HZ.end()
            ));
        }
        if let Some(target) = self.target {
            check_target(target).map_err(|why| format!("OSC to {target}: {why}"))?;
        }
        Ok(())
    }
}

/// Whether one receiver can listen at `target`.
fn check_target(target: SocketAddr) -> Result<(), &'static str> {
    if target.port() == 0 {
        return Err("port 0");
    }
    if target.ip().is_unspecified() || target.ip().is_multicast() {
        return Err("not an address one receiver listens on");
    }
    Ok(())
}

/// VMC out: each slot's performer as a VMC "performer" to one receiver, so six performers can
/// drive six avatar applications.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct VmcSettings {
    /// Sending at all.
    pub enabled: bool,
    /// Per slot, the receiver its performer goes to (none: the slot is not sent).
    pub targets: [Option<SocketAddr>; SLOT_COUNT],
    /// At most this many bundles a second to each receiver (1..=120); the pipeline's rate when
    /// it is lower.
    pub max_rate_hz: u16,
}

impl Default for VmcSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            targets: [None; SLOT_COUNT],
            max_rate_hz: 60,
        }
    }
}

impl VmcSettings {
    /// The range of [`VmcSettings::max_rate_hz`].
    pub const RATES_HZ: std::ops::RangeInclusive<u16> = 1..=120;

    /// Checks the rate and that every target is an address a packet can go to.
    pub fn validate(&self) -> Result<(), String> {
        if !Self::RATES_HZ.contains(&self.max_rate_hz) {
            return Err(format!(
                "VMC at {} bundles a second: choose {} to {}",
                self.max_rate_hz,
                Self::RATES_HZ.start(),
                Self::RATES_HZ.end()
            ));
        }
        for (slot, target) in self.targets.iter().enumerate() {
            let Some(target) = target else { continue };
            check_target(*target)
                .map_err(|why| format!("slot {}: VMC to {target}: {why}", slot + 1))?;
        }
        Ok(())
    }
}

/// How one output is doing, over the last second.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OutputHealth {
    /// The output's name ("VMC").
    pub name: String,
    /// Whether it is on.
    pub enabled: bool,
    /// Packets sent per second.
    pub packets_per_s: f32,
    /// Packets that could not be sent, since the bridge started.
    pub errors: u64,
    /// The last error, if any.
    pub last_error: Option<String>,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hostile_settings_are_refused_with_a_sentence() {
        let mut settings = VmcSettings::default();
        assert_eq!(settings.validate(), Ok(()));
        settings.max_rate_hz = 0;
        assert!(settings.validate().is_err_and(|e| e.contains("1 to 120")));
        settings.max_rate_hz = 30;
        for bad in [
            "0.0.0.0:39539",
            "127.0.0.1:0",
            "239.0.0.1:39539",
            "[::]:39539",
        ] {
            settings.targets[2] = bad.parse().ok();
            let error = settings.validate().unwrap_err();
            assert!(error.starts_with("slot 3:"), "{bad}: {error}");
        }
        settings.targets[2] = "192.168.1.20:39539".parse().ok();
        assert_eq!(settings.validate(), Ok(()));
    }

    #[test]
    fn hostile_osc_settings_are_refused_with_a_sentence() {
        let mut settings = OscOutSettings::default();
        assert_eq!(settings.validate(), Ok(()));
        settings.max_rate_hz = 500;
        assert!(settings.validate().is_err_and(|e| e.contains("1 to 120")));
        settings.max_rate_hz = 30;
        for bad in ["0.0.0.0:7000", "10.0.0.2:0", "239.1.1.1:7000"] {
            settings.target = bad.parse().ok();
            assert!(
                settings.validate().is_err_and(|e| e.starts_with("OSC to")),
                "{bad}"
            );
        }
        settings.target = "10.0.0.2:7000".parse().ok();
        assert_eq!(settings.validate(), Ok(()));
    }
}
