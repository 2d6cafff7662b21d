//! The recorder: appends every raw frame to a take on its own named thread, so a slow disk never
//! stalls the pipeline. Each frame is handed to the kernel as soon as it is written (a crash or
//! `kill -9` of the bridge loses nothing written) and synced to the disk every second (a power
//! cut loses at most the last second).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use crate::rate_log::{RateLimited, suppressed_note};
use crate::source::RawFrame;

/// Frames that may wait for the disk: two seconds at 30 Hz.
const QUEUE: usize = 60;
const SYNC_EVERY: Duration = Duration::from_secs(1);

/// Frames dropped for a slow disk are logged a few times a minute, with a count.
static DROPPED_LOG: RateLimited = RateLimited::new(Duration::from_secs(20), 2);

/// What the recorder thread and its handle share.
#[derive(Debug, Default)]
struct Shared {
    written: AtomicU64,
    dropped: AtomicU64,
    failure: Mutex<Option<String>>,
}

/// Sends frames to the recorder thread. Dropping it ends the take.
#[derive(Debug)]
pub struct RecorderHandle {
    tx: SyncSender<RawFrame>,
    shared: Arc<Shared>,
    path: PathBuf,
}

/// Lets the show service see a take fail while the pipeline holds its [`RecorderHandle`].
#[derive(Clone, Debug)]
pub struct RecordingWatch {
    shared: Arc<Shared>,
}

impl RecordingWatch {
    /// Why the recording stopped by itself (a full disk), with what the take keeps.
    pub fn failure(&self) -> Option<String> {
        self.shared
            .failure
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    /// Frames written to the take so far.
    pub fn frames_written(&self) -> u64 {
        self.shared.written.load(Ordering::Relaxed)
    }
}

impl RecorderHandle {
    /// Queues a frame; if the disk is too slow the frame is dropped, counted and logged.
    pub fn record(&self, frame: &RawFrame) {
        match self.tx.try_send(frame.clone()) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                let dropped = self.shared.dropped.fetch_add(1, Ordering::Relaxed) + 1;
                if let Some(suppressed) = DROPPED_LOG.allow() {
                    tracing::warn!(
                        "the disk is too slow for {}: {dropped} frames left out of the take so \
                         far{}",
                        self.path.display(),
                        suppressed_note(suppressed)
                    );
                }
            }
            // The recorder stopped on an error; the show service reports it.
            Err(TrySendError::Disconnected(_)) => {}
        }
    }

    /// Frames dropped because the disk was too slow.
    pub fn dropped(&self) -> u64 {
        self.shared.dropped.load(Ordering::Relaxed)
    }

    /// The take being written.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A watch on this take's health for the show service.
    pub fn watch(&self) -> RecordingWatch {
        RecordingWatch {
            shared: self.shared.clone(),
        }
    }
}

/// Starts recording to `path`, which must not exist yet (a take is never overwritten).
pub struct Recorder;

impl Recorder {
    /// Creates the take and its writer thread.
    pub fn start(path: &Path) -> std::io::Result<RecorderHandle> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)?;
        let mut writer = std::io::BufWriter::new(file);
        if let Err(err) = writer
            .write_all(&super::header())
            .and_then(|()| writer.flush())
        {
            // Not even the header fits: no empty take is left behind.
            drop(writer);
            std::fs::remove_file(path).ok();
            return Err(err);
        }
        let (tx, rx) = sync_channel::<RawFrame>(QUEUE);
        let shared = Arc::new(Shared::default());
        let thread_shared = shared.clone();
        let shown = path.display().to_string();
        std::thread::Builder::new()
            .name("recorder".to_owned())
            .spawn(move || write_take(writer, &rx, &thread_shared, &shown))?;
        Ok(RecorderHandle {
            tx,
            shared,
            path: path.to_path_buf(),
        })
    }
}

/// The recorder thread: appends records until the handle is dropped or the disk fails.
fn write_take(
    mut writer: std::io::BufWriter<std::fs::File>,
    rx: &std::sync::mpsc::Receiver<RawFrame>,
    shared: &Shared,
    shown: &str,
) {
    let mut last_sync = Instant::now();
    // Bytes of whole records handed to the kernel: what the take keeps if the disk fails.
    let mut whole_len = super::header().len() as u64;
    let mut first_and_last_micros: Option<(u64, u64)> = None;
    while let Ok(frame) = rx.recv() {
        let record = super::encode_record(&frame);
        let written = writer.write_all(&record).and_then(|()| writer.flush());
        let synced = written.and_then(|()| {
            if last_sync.elapsed() >= SYNC_EVERY {
                last_sync = Instant::now();
                writer.get_ref().sync_data()
            } else {
                Ok(())
            }
        });
        if let Err(err) = synced {
            // Cut the take back to its last whole frame (shrinking needs no space) and say
            // what it keeps: a full disk never leaves a take that looks complete, or a torn one.
            let file = writer.get_ref();
            let kept = file.set_len(whole_len).and_then(|()| file.sync_all());
            let frames = shared.written.load(Ordering::Relaxed);
            let seconds = first_and_last_micros
                .map_or(0.0, |(first, last)| last.saturating_sub(first) as f64 / 1e6);
            let mut failure = format!(
                "recording to {shown} stopped: {err}; the take keeps {frames} frames \
                 ({seconds:.1} s)"
            );
            if let Err(kept) = kept {
                failure.push_str(&format!(
                    ", but could not be cut to its last whole frame ({kept})"
                ));
            }
            tracing::error!("{failure}");
            *shared
                .failure
                .lock()
                .unwrap_or_else(PoisonError::into_inner) = Some(failure);
            // Whatever BufWriter still holds cannot be written either; it is dropped with the
            // file (nothing more reaches the disk).
            let (_file, _unwritten) = writer.into_parts();
            return;
        }
        whole_len += record.len() as u64;
        shared.written.fetch_add(1, Ordering::Relaxed);
        let t = frame.sensor_time_micros;
        first_and_last_micros = Some(first_and_last_micros.map_or((t, t), |(first, _)| (first, t)));
    }
    writer.get_ref().sync_all().ok();
    let dropped = shared.dropped.load(Ordering::Relaxed);
    tracing::info!(
        "recorded {} frames to {shown}{}",
        shared.written.load(Ordering::Relaxed),
        if dropped > 0 {
            format!(" ({dropped} left out: the disk was too slow)")
        } else {
            String::new()
        }
    );
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    #[test]
    fn a_recording_reads_back_and_is_never_overwritten() {
        let dir = std::env::temp_dir().join(format!("kehastus-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("show.take");
        std::fs::remove_file(&path).ok();
        let scene = DemoScene::new(2);
        let frames: Vec<RawFrame> = (0..50).map(|i| scene.frame_at(i)).collect();
        let handle = Recorder::start(&path).unwrap();
        for frame in &frames {
            handle.record(frame);
        }
        drop(handle);
        // The thread finishes on its own; wait for the file to hold every frame.
        let deadline = Instant::now() + Duration::from_secs(5);
        loop {
            let contents = super::super::read(&path).unwrap();
            if contents.frames.len() == frames.len() || Instant::now() > deadline {
                assert_eq!(contents.frames, frames);
                break;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        assert!(Recorder::start(&path).is_err(), "an existing take is kept");
        std::fs::remove_dir_all(&dir).ok();
    }
}
