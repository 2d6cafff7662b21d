//! Show control from other tools: cues sent over OSC (QLab's Network cues, TouchOSC, Max…),
//! what the operator sets for it (part of the show state).

use std::net::IpAddr;

use serde::{Deserialize, Serialize};

/// The UDP port cues come in on unless the operator picks another: next to the bridge's own
/// 8420 (QLab itself listens on 53000, so a QLab machine can run a bridge too).
pub const OSC_IN_DEFAULT_PORT: u16 = 8421;

/// The name of the cues' health among the bridge's outputs' (it is counted like one: cues
/// applied a second, refusals and ignored senders as errors, the last one said).
pub const OSC_IN_NAME: &str = "OSC cues in";

/// The most senders an allow-list holds.
pub const MAX_CUE_SENDERS: usize = 16;

/// OSC cues in: off by default; on, only the listed machines may send them.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct OscInSettings {
    /// Listening at all.
    pub enabled: bool,
    /// The UDP port, on the address the bridge listens on.
    pub port: u16,
    /// The machines allowed to send cues (the QLab computer, `127.0.0.1` for this one); cues
    /// from anywhere else are ignored, unanswered.
    pub allowed_senders: Vec<IpAddr>,
}

impl Default for OscInSettings {
    fn default() -> Self {
        Self {
            enabled: false,
            port: OSC_IN_DEFAULT_PORT,
            allowed_senders: Vec::new(),
        }
    }
}

impl OscInSettings {
    /// Checks the port and the allow-list; on, it must name at least one sender.
    pub fn validate(&self) -> Result<(), String> {
        if self.port == 0 {
            return Err("OSC cues on port 0: choose a port from 1 to 65535".to_owned());
        }
        if self.allowed_senders.len() > MAX_CUE_SENDERS {
            return Err(format!(
                "{} senders allowed to send cues: at most {MAX_CUE_SENDERS}",
                self.allowed_senders.len()
            ));
        }
        if let Some(bad) = self
            .allowed_senders
            .iter()
            .find(|ip| ip.is_unspecified() || ip.is_multicast())
        {
            return Err(format!("{bad} is not the address of one machine"));
        }
        if self.enabled && self.allowed_senders.is_empty() {
            return Err(
                "OSC cues on, but nobody may send them: add the sending machine's address \
                 (127.0.0.1 for this one)"
                    .to_owned(),
            );
        }
        Ok(())
    }

    /// Whether a cue from `sender` is taken (IPv4 senders match as IPv4 even when they arrive
    /// on an IPv6 socket).
    pub fn allows(&self, sender: IpAddr) -> bool {
        let sender = sender.to_canonical();
        self.allowed_senders
            .iter()
            .any(|allowed| allowed.to_canonical() == sender)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hostile_settings_are_refused_with_a_sentence() {
        let mut settings = OscInSettings::default();
        assert_eq!(settings.validate(), Ok(()));
        settings.enabled = true;
        assert!(settings.validate().is_err_and(|e| e.contains("nobody")));
        settings.allowed_senders = vec!["192.168.1.30".parse().unwrap()];
        assert_eq!(settings.validate(), Ok(()));
        settings.port = 0;
        assert!(settings.validate().is_err_and(|e| e.contains("port 0")));
        settings.port = 53100;
        for bad in ["0.0.0.0", "::", "224.0.0.1"] {
            settings.allowed_senders = vec![bad.parse().unwrap()];
            assert!(settings.validate().is_err(), "{bad}");
        }
        settings.allowed_senders = vec!["10.0.0.1".parse().unwrap(); MAX_CUE_SENDERS + 1];
        assert!(settings.validate().is_err_and(|e| e.contains("at most")));
    }

    #[test]
    fn only_listed_senders_are_allowed_in_either_family() {
        let settings = OscInSettings {
            enabled: true,
            port: 9000,
            allowed_senders: vec!["127.0.0.1".parse().unwrap()],
        };
        assert!(settings.allows("127.0.0.1".parse().unwrap()));
        assert!(settings.allows("::ffff:127.0.0.1".parse().unwrap()));
        assert!(!settings.allows("127.0.0.2".parse().unwrap()));
    }
}
