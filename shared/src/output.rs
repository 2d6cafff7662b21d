//! The bridge's outputs besides the stage's WebSocket stream: what the operator sets (part of
//! the show state) and how each output is doing (part of the bridge's status).

use std::net::SocketAddr;

use serde::{Deserialize, Serialize};

use crate::SLOT_COUNT;

/// The port a VMC receiver (VSeeFace, Warudo, VNyan, VMagicMirror) listens on by default.
pub const VMC_DEFAULT_PORT: u16 = 39539;

/// Every output's settings.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct OutputSettings {
    /// The Virtual Motion Capture protocol (OSC over UDP).
    pub vmc: VmcSettings,
}

impl OutputSettings {
    /// Checks every output's settings.
    pub fn validate(&self) -> Result<(), String> {
        self.vmc.validate()
    }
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
            if target.port() == 0 {
                return Err(format!("slot {}: VMC to {target}: port 0", slot + 1));
            }
            let ip = target.ip();
            if ip.is_unspecified() || ip.is_multicast() {
                return Err(format!(
                    "slot {}: VMC to {target}: not an address one receiver listens on",
                    slot + 1
                ));
            }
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
}
