//! The recorder: appends every raw frame to a take on its own named thread, so a slow disk never
//! stalls the pipeline. Each frame is handed to the kernel as soon as it is written (a crash or
//! `kill -9` of the bridge loses nothing written) and synced to the disk every second (a power
//! cut loses at most the last second).

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::{SyncSender, TrySendError, sync_channel};
use std::time::{Duration, Instant};

use crate::source::RawFrame;

/// Frames that may wait for the disk: two seconds at 30 Hz.
const QUEUE: usize = 60;
const SYNC_EVERY: Duration = Duration::from_secs(1);

/// Sends frames to the recorder thread. Dropping it ends the take.
#[derive(Debug)]
pub struct RecorderHandle {
    tx: SyncSender<RawFrame>,
    dropped: Arc<AtomicU64>,
    path: PathBuf,
}

impl RecorderHandle {
    /// Queues a frame; if the disk is too slow the frame is dropped and counted.
    pub fn record(&self, frame: &RawFrame) {
        match self.tx.try_send(frame.clone()) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) => {
                self.dropped.fetch_add(1, Ordering::Relaxed);
            }
            Err(TrySendError::Disconnected(_)) => {} // The recorder stopped on an error it logged.
        }
    }

    /// Frames dropped because the disk was too slow.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }

    /// The take being written.
    pub fn path(&self) -> &Path {
        &self.path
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
        writer.write_all(&super::header())?;
        writer.flush()?;
        let (tx, rx) = sync_channel::<RawFrame>(QUEUE);
        let shown = path.display().to_string();
        std::thread::Builder::new()
            .name("recorder".to_owned())
            .spawn(move || {
                let mut last_sync = Instant::now();
                let mut frames = 0u64;
                while let Ok(frame) = rx.recv() {
                    let written = writer
                        .write_all(&super::encode_record(&frame))
                        .and_then(|()| writer.flush());
                    let synced = if last_sync.elapsed() >= SYNC_EVERY {
                        last_sync = Instant::now();
                        writer.get_ref().sync_data()
                    } else {
                        Ok(())
                    };
                    if let Err(err) = written.and(synced) {
                        tracing::error!("recording to {shown} stopped: {err}");
                        return;
                    }
                    frames += 1;
                }
                writer.get_ref().sync_all().ok();
                tracing::info!("recorded {frames} frames to {shown}");
            })?;
        Ok(RecorderHandle {
            tx,
            dropped: Arc::default(),
            path: path.to_path_buf(),
        })
    }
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
