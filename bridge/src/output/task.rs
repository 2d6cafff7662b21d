//! The one loop every output runs in, and the registry of outputs the status, `/metrics` and the
//! dashboard read.
//!
//! An [`Output`] says only what is its own: how it reads the show's settings, what it does with
//! a frame, and what else it waits for (OSC cues in: a datagram). [`run`] does the rest for
//! all of them alike: it stops at shutdown, hands over the show's settings whenever they
//! change, counts what was sent each second into the output's [`OutputCounters`], and gives
//! the output only the newest frame, when it is ready for one.

use std::future::Future;
use std::sync::Arc;
use std::time::Duration;

use shared::StageFrame;
use shared::output::OutputHealth;
use shared::show::ShowState;
use tokio::sync::watch;

use super::OutputCounters;
use crate::hub::Hub;
use crate::metrics::OutputTotals;

/// What one output does; the loop around it is [`run`]'s.
pub trait Output: Send + 'static {
    /// What else it waits for besides frames and the show (a datagram for OSC cues in);
    /// [`std::convert::Infallible`] for an output that waits for nothing else.
    type Event: Send;

    /// Its name in the status, `/metrics` and the dashboard.
    const NAME: &'static str;

    /// Whether it is given frames at all (OSC cues in are not).
    const READS_FRAMES: bool = true;

    /// Takes the show's settings, at the start and after every change of the show; returns
    /// whether the output is on.
    fn configure(
        &mut self,
        show: &ShowState,
        counters: &OutputCounters,
    ) -> impl Future<Output = bool> + Send;

    /// Sends the newest frame, while on; returns how many packets went out (failures go to
    /// `counters.error`).
    fn frame(
        &mut self,
        _frame: &StageFrame,
        _counters: &OutputCounters,
    ) -> impl Future<Output = u32> + Send {
        async { 0 }
    }

    /// The next event; pending forever for an output that waits for nothing else.
    fn next_event(&mut self) -> impl Future<Output = Self::Event> + Send {
        std::future::pending()
    }

    /// Handles an event; returns how many packets it counts as (for OSC cues in: cues
    /// applied).
    fn event(
        &mut self,
        _event: Self::Event,
        _counters: &OutputCounters,
    ) -> impl Future<Output = u32> + Send {
        async { 0 }
    }
}

/// What every output's loop reads.
#[derive(Clone, Debug)]
pub struct Links {
    /// The frames.
    pub frames: Hub,
    /// The show, for the settings.
    pub show: watch::Receiver<Arc<ShowState>>,
    /// Becomes `true` when the bridge shuts down.
    pub shutdown: watch::Receiver<bool>,
}

/// Runs `output` until shutdown (or until the pipeline or the show service is gone).
pub async fn run<O: Output>(mut output: O, links: Links, counters: Arc<OutputCounters>) {
    let Links {
        frames,
        mut show,
        mut shutdown,
    } = links;
    let mut frames = frames.subscribe();
    let current = show.borrow_and_update().clone();
    let mut on = output.configure(&current, &counters).await;
    counters.set_enabled(on);
    let mut second = tokio::time::interval(Duration::from_secs(1));
    let mut sent_this_second = 0u32;
    loop {
        tokio::select! {
            _ = shutdown.changed() => return,
            changed = show.changed() => {
                if changed.is_err() {
                    return; // The show service is gone: shutting down.
                }
                let current = show.borrow_and_update().clone();
                on = output.configure(&current, &counters).await;
                counters.set_enabled(on);
            }
            _ = second.tick() => {
                counters.set_packets_per_s(sent_this_second);
                sent_this_second = 0;
            }
            changed = frames.changed(), if O::READS_FRAMES => {
                if changed.is_err() {
                    return; // The pipeline is gone.
                }
                let newest = frames.borrow_and_update().clone();
                if let (true, Some(newest)) = (on, newest) {
                    let sent = output.frame(newest.frame(), &counters).await;
                    sent_this_second = sent_this_second.saturating_add(sent);
                }
            }
            event = output.next_event() => {
                let sent = output.event(event, &counters).await;
                sent_this_second = sent_this_second.saturating_add(sent);
            }
        }
    }
}

/// The outputs that are running, in the order they were started: what the status lists and
/// `/metrics` counts. Cheap to clone.
#[derive(Clone, Debug, Default)]
pub struct Outputs {
    running: Arc<[(&'static str, Arc<OutputCounters>)]>,
}

/// Starts outputs and lists them, for [`Outputs`].
#[derive(Debug)]
pub struct Starter {
    links: Links,
    running: Vec<(&'static str, Arc<OutputCounters>)>,
}

impl Starter {
    /// Outputs fed from `links`.
    pub fn new(links: Links) -> Self {
        Self {
            links,
            running: Vec::new(),
        }
    }

    /// Starts `output` on its own task and lists it.
    pub fn start<O: Output>(&mut self, output: O) {
        let counters = Arc::new(OutputCounters::default());
        self.running.push((O::NAME, counters.clone()));
        tokio::spawn(run(output, self.links.clone(), counters));
    }

    /// The list of what was started.
    pub fn finish(self) -> Outputs {
        Outputs {
            running: self.running.into(),
        }
    }
}

impl Outputs {
    /// Each output's health, for the status.
    pub fn health(&self) -> Vec<OutputHealth> {
        self.running
            .iter()
            .map(|(name, counters)| counters.health(name))
            .collect()
    }

    /// Each output's running totals, for `/metrics`.
    pub fn totals(&self) -> Vec<OutputTotals> {
        self.running
            .iter()
            .map(|(name, counters)| OutputTotals {
                name: (*name).to_owned(),
                packets: counters.packets(),
                errors: counters.errors(),
            })
            .collect()
    }
}
