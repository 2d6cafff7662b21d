//! What an output's task tells the status about itself.

use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, AtomicU64, Ordering};

use shared::output::OutputHealth;

/// One output's counters, written by its task and read for the bridge's status.
#[derive(Debug, Default)]
pub struct OutputCounters {
    enabled: AtomicBool,
    packets_per_s_bits: AtomicU32,
    packets: AtomicU64,
    errors: AtomicU64,
    last_error: Mutex<Option<String>>,
}

impl OutputCounters {
    /// Whether the output is on.
    pub fn set_enabled(&self, enabled: bool) {
        self.enabled.store(enabled, Ordering::Relaxed);
    }

    /// The packets sent over the last second (they count into the total too).
    pub fn set_packets_per_s(&self, count: u32) {
        self.packets_per_s_bits
            .store((count as f32).to_bits(), Ordering::Relaxed);
        self.packets.fetch_add(u64::from(count), Ordering::Relaxed);
    }

    /// Packets sent since the bridge started, counted at the end of each second.
    pub fn packets(&self) -> u64 {
        self.packets.load(Ordering::Relaxed)
    }

    /// Errors since the bridge started.
    pub fn errors(&self) -> u64 {
        self.errors.load(Ordering::Relaxed)
    }

    /// A packet that could not be sent, and why.
    pub fn error(&self, why: String) {
        self.errors.fetch_add(1, Ordering::Relaxed);
        let mut last = self
            .last_error
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        *last = Some(why);
    }

    /// The output's health for the status, under `name`.
    pub fn health(&self, name: &str) -> OutputHealth {
        OutputHealth {
            name: name.to_owned(),
            enabled: self.enabled.load(Ordering::Relaxed),
            packets_per_s: f32::from_bits(self.packets_per_s_bits.load(Ordering::Relaxed)),
            errors: self.errors.load(Ordering::Relaxed),
            last_error: self
                .last_error
                .lock()
                .unwrap_or_else(std::sync::PoisonError::into_inner)
                .clone(),
        }
    }
}
