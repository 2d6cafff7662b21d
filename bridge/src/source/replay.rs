//! Replays recorded frames through the live pipeline: at any speed, looped or once, paused and
//! moved by the operator. Sensor times keep increasing across loops and seeks, so the filters
//! and the tracker see time go forward, with a cut where the replay jumped.

use std::path::PathBuf;
use std::time::{Duration, Instant};

use shared::source::{ReplayProgress, Transport};

use super::{Backend, Poll, RawFrame, Source, SourceError};
use crate::take::MAX_TAKE_BYTES;

/// How long a replay waits inside one call before it answers `Idle`.
const LONGEST_WAIT: Duration = Duration::from_millis(50);

/// A recording file as a source: read when opened, so a file that appears or is repaired is
/// picked up by the next attempt.
#[derive(Clone, Debug)]
pub struct ReplayBackend {
    /// The file.
    pub path: PathBuf,
    /// 1 = as recorded.
    pub speed: f32,
    /// Start over at the end.
    pub looped: bool,
    /// Where the first run starts, seconds into the recording (the command line's `--from`).
    pub start_s: f32,
    /// Play in step with the wall clock: at every moment the position is the Unix time modulo
    /// the recording's length, so several nodes replaying views of one show on PCs with one
    /// time (NTP) show the same moment, as their sensors would.
    pub in_step: bool,
}

impl Backend for ReplayBackend {
    fn name(&self) -> String {
        let file = self.path.file_name().map_or_else(
            || self.path.display().to_string(),
            |name| name.to_string_lossy().into_owned(),
        );
        format!("replay {file}")
    }

    fn open(&mut self) -> Result<Box<dyn Source>, SourceError> {
        let unavailable =
            |why: String| SourceError::Unavailable(format!("{}: {why}", self.path.display()));
        let size = std::fs::metadata(&self.path)
            .map_err(|err| unavailable(err.to_string()))?
            .len();
        if size > MAX_TAKE_BYTES as u64 {
            return Err(unavailable(format!(
                "{size} bytes is more than the {MAX_TAKE_BYTES} a replay reads"
            )));
        }
        let frames =
            crate::take::load_any(&self.path).map_err(|err| unavailable(err.to_string()))?;
        let mut replay = ReplaySource::new(frames, self.speed, self.looped)
            .ok_or_else(|| unavailable("it holds no frames".to_owned()))?;
        if self.in_step {
            // Views of one show recorded for one length share a lap whatever their jitter:
            // the length rounded to a tenth of a second (never shorter than the recording).
            let tenth = 100_000;
            let last = replay.offsets.last().copied().unwrap_or(0);
            let lap = (replay.lap_micros + tenth / 2) / tenth * tenth;
            replay.lap_micros = lap.max(last + 1);
            let at = crate::time::unix_time_micros() % replay.lap_micros;
            replay.transport(Transport::Seek {
                at_s: (at as f64 * 1e-6) as f32,
            });
        } else if self.start_s > 0.0 {
            replay.transport(Transport::Seek { at_s: self.start_s });
            self.start_s = 0.0; // A reopened replay starts at the start.
        }
        Ok(Box::new(replay))
    }
}

/// A recording played back as a live source.
pub struct ReplaySource {
    frames: Vec<RawFrame>,
    /// Each frame's time from the first, µs.
    offsets: Vec<u64>,
    /// The recording plus one frame period: a loop's seam looks like a frame.
    lap_micros: u64,
    period_micros: u64,
    speed: f64,
    looped: bool,
    paused: bool,
    ended: bool,
    /// The next frame to give.
    index: usize,
    /// The play clock: the recording's position was `anchor_position` at `anchor_at`.
    anchor_at: Instant,
    anchor_position: u64,
    /// The sensor clock given out: always increasing.
    out_micros: u64,
    last_offset: Option<u64>,
}

impl ReplaySource {
    /// A replay of `frames` (in time order); `None` if there are none.
    pub fn new(frames: Vec<RawFrame>, speed: f32, looped: bool) -> Option<Self> {
        let origin = frames.first()?.sensor_time_micros;
        let offsets: Vec<u64> = frames
            .iter()
            .map(|f| f.sensor_time_micros.saturating_sub(origin))
            .collect();
        let period_micros = offsets
            .windows(2)
            .map(|w| w[1].saturating_sub(w[0]))
            .filter(|&d| d > 0)
            .min()
            .unwrap_or(33_333);
        let lap_micros = offsets.last().copied().unwrap_or(0) + period_micros;
        Some(Self {
            out_micros: origin,
            frames,
            offsets,
            lap_micros,
            period_micros,
            speed: f64::from(speed).max(1e-3),
            looped,
            paused: false,
            ended: false,
            index: 0,
            anchor_at: Instant::now(),
            anchor_position: 0,
            last_offset: None,
        })
    }

    /// The frame rate of the recording, Hz.
    pub fn rate_hz(&self) -> f32 {
        let span = self.lap_micros as f32 * 1e-6;
        if span > 0.0 {
            self.frames.len() as f32 / span
        } else {
            30.0
        }
    }

    /// The recording's position now, µs from its start.
    fn position(&self) -> u64 {
        if self.paused || self.ended {
            return self.anchor_position;
        }
        let played = self.anchor_at.elapsed().as_secs_f64() * 1e6 * self.speed;
        self.anchor_position + played as u64
    }

    fn anchor(&mut self, position: u64) {
        self.anchor_at = Instant::now();
        self.anchor_position = position;
    }

    fn seek(&mut self, position: u64) {
        self.index = self.offsets.partition_point(|&o| o < position);
        self.anchor(position);
        self.ended = false;
        self.last_offset = None; // A jump: the next frame comes one period after the last.
    }

    /// The next frame if it is due now, else how long until it is.
    fn due(&mut self) -> Result<RawFrame, Option<Duration>> {
        if self.index >= self.frames.len() {
            if !self.looped {
                self.anchor(self.lap_micros - self.period_micros);
                self.ended = true;
                return Err(None);
            }
            let over = self.position().saturating_sub(self.lap_micros);
            self.index = 0;
            self.anchor(over);
            self.last_offset = None;
        }
        let offset = self.offsets[self.index];
        let now = self.position();
        if offset > now {
            let wait = (offset - now) as f64 / self.speed;
            return Err(Some(Duration::from_micros(wait as u64)));
        }
        let step = match self.last_offset {
            Some(last) if offset > last => offset - last,
            _ => self.period_micros,
        };
        self.out_micros += step;
        self.last_offset = Some(offset);
        let mut frame = self.frames[self.index].clone();
        frame.sensor_time_micros = self.out_micros;
        self.index += 1;
        Ok(frame)
    }
}

impl Source for ReplaySource {
    fn next_frame(&mut self) -> Result<Poll, SourceError> {
        if self.paused {
            std::thread::sleep(LONGEST_WAIT);
            return Ok(Poll::Idle);
        }
        match self.due() {
            Ok(frame) => Ok(Poll::Frame(frame)),
            Err(None) => Ok(Poll::Ended),
            Err(Some(wait)) => {
                std::thread::sleep(wait.min(LONGEST_WAIT));
                Ok(match self.due() {
                    Ok(frame) => Poll::Frame(frame),
                    Err(None) => Poll::Ended,
                    Err(Some(_)) => Poll::Idle,
                })
            }
        }
    }

    fn transport(&mut self, transport: Transport) {
        match transport {
            Transport::Pause if !self.paused => {
                let position = self.position();
                self.anchor(position);
                self.paused = true;
            }
            Transport::Play if self.ended => {
                self.paused = false;
                self.seek(0);
            }
            Transport::Play if self.paused => {
                self.paused = false;
                let position = self.anchor_position;
                self.anchor(position);
            }
            Transport::Seek { at_s } => {
                let at = ((f64::from(at_s) * 1e6) as u64).min(self.lap_micros - self.period_micros);
                self.seek(at);
            }
            Transport::Pause | Transport::Play => {}
        }
    }

    fn set_playback(&mut self, speed: f32, looped: bool) {
        let position = self.position();
        self.speed = f64::from(speed).max(1e-3);
        self.looped = looped;
        if !self.ended {
            self.anchor(position);
        }
    }

    fn progress(&self) -> Option<ReplayProgress> {
        let duration = self.lap_micros - self.period_micros;
        Some(ReplayProgress {
            position_s: self.position().min(duration) as f32 * 1e-6,
            duration_s: duration as f32 * 1e-6,
            paused: self.paused,
            speed: self.speed as f32,
            looped: self.looped,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::source::demo::DemoScene;

    /// One second of the demo, 31 frames.
    fn recording() -> Vec<RawFrame> {
        let scene = DemoScene::new(1);
        (0..31).map(|i| scene.frame_at(i)).collect()
    }

    /// Frames until `count` came or the replay ended or `timeout` passed.
    fn play(replay: &mut ReplaySource, count: usize, timeout: Duration) -> Vec<u64> {
        let start = Instant::now();
        let mut times = Vec::new();
        while times.len() < count && start.elapsed() < timeout {
            match replay.next_frame() {
                Ok(Poll::Frame(frame)) => times.push(frame.sensor_time_micros),
                Ok(Poll::Ended) => break,
                Ok(Poll::Idle) => {}
                Err(err) => panic!("{err}"),
            }
        }
        times
    }

    #[test]
    fn a_loop_at_ten_times_speed_keeps_time_going_forward() {
        let mut replay = ReplaySource::new(recording(), 10.0, true).unwrap();
        let start = Instant::now();
        let times = play(&mut replay, 70, Duration::from_secs(5));
        // 70 frames of a 31-frame second at 10×: a bit over two laps in about 0.23 s.
        assert_eq!(times.len(), 70);
        assert!(times.windows(2).all(|w| w[1] > w[0]), "{times:?}");
        let took = start.elapsed().as_secs_f64();
        assert!((0.15..1.0).contains(&took), "{took} s");
        assert!((replay.rate_hz() - 30.0).abs() < 1.0);
    }

    #[test]
    fn once_ends_and_play_starts_it_again() {
        let mut replay = ReplaySource::new(recording(), 10.0, false).unwrap();
        assert_eq!(play(&mut replay, 100, Duration::from_secs(5)).len(), 31);
        assert!(matches!(replay.next_frame(), Ok(Poll::Ended)));
        assert!(replay.progress().is_some_and(|p| p.position_s > 0.99));
        replay.transport(Transport::Play);
        assert_eq!(play(&mut replay, 100, Duration::from_secs(5)).len(), 31);
    }

    #[test]
    fn pause_holds_and_seek_jumps() {
        let mut replay = ReplaySource::new(recording(), 10.0, false).unwrap();
        play(&mut replay, 5, Duration::from_secs(5));
        replay.transport(Transport::Pause);
        let held = replay.progress().unwrap();
        assert!(held.paused);
        assert!(matches!(replay.next_frame(), Ok(Poll::Idle)));
        assert_eq!(replay.progress().unwrap().position_s, held.position_s);
        replay.transport(Transport::Seek { at_s: 0.5 });
        replay.transport(Transport::Play);
        // From half-way, the rest of the second: about 16 frames.
        let rest = play(&mut replay, 100, Duration::from_secs(5));
        assert!((15..=17).contains(&rest.len()), "{}", rest.len());
        replay.set_playback(2.0, true);
        let progress = replay.progress().unwrap();
        assert!(progress.looped && progress.speed == 2.0);
    }
}
