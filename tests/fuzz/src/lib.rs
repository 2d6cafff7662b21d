//! What the fuzzers check: one function per cargo-fuzz target, each taking arbitrary bytes the
//! way the bridge or a page takes them from outside (a socket, a file, an upload) and panicking
//! only when a property breaks. Decoders may refuse anything; what they accept must be usable.
//!
//! - `protocol_binary`, `protocol_json`: a message that decodes encodes to one that decodes to
//!   the same encoding (both directions, both forms).
//! - `show_commands`: a refused command changes nothing; an accepted one leaves a valid show that
//!   the show file saves and reads back unchanged.
//! - `show_file`: a show file that reads writes back to a file that reads to the same text.
//! - `take_reader`: every frame a take yields passes [`RawFrame::check`], and written out again
//!   reads back equal.
//! - `recordings`: every importer, through the format detection and directly; what any of them
//!   yields passes [`RawFrame::check`].
//! - `model_check`: the upload check never panics, and a model it accepts poses to finite
//!   matrices. Time and memory are bounded by libFuzzer's `-timeout` and `-rss_limit_mb`.
//!
//! `cargo xtask fuzz` runs them (README); `tests/inputs.rs` replays the seeds and every input in
//! `regressions/` in the ordinary test run.

pub mod seeds;

use std::fmt::Debug;
use std::path::{Path, PathBuf};

use bridge::show::store::{SavedShow, ShowFile};
use bridge::source::RawFrame;
use bridge::take::{self, import};
use shared::avatar::model::AvatarModel;
use shared::humanoid::HumanoidPose;
use shared::protocol::{ClientMsg, Message, ServerMsg};
use shared::show::Command;

/// A fuzz target: its name (the binary in `fuzz_targets/`), the property, and whether an input
/// is one the target's reader accepts (so a seed that stopped being one fails a test).
pub struct Target {
    /// The cargo-fuzz target's name.
    pub name: &'static str,
    /// Checks the property on one input.
    pub run: fn(&[u8]),
    /// Whether the reader under test accepts `data`.
    pub accepts: fn(&[u8]) -> bool,
}

/// Every target.
pub const TARGETS: [Target; 7] = [
    Target {
        name: "protocol_binary",
        run: protocol_binary,
        accepts: |data| ClientMsg::decode(data).is_ok() || ServerMsg::decode(data).is_ok(),
    },
    Target {
        name: "protocol_json",
        run: protocol_json,
        accepts: |data| {
            std::str::from_utf8(data).is_ok_and(|text| {
                ClientMsg::from_json(text).is_ok() || ServerMsg::from_json(text).is_ok()
            })
        },
    },
    Target {
        name: "show_commands",
        run: show_commands,
        accepts: |data| !commands(data).is_empty(),
    },
    Target {
        name: "show_file",
        run: show_file,
        accepts: |data| show_file_at().parse(data.to_vec()).is_ok(),
    },
    Target {
        name: "take_reader",
        run: take_reader,
        accepts: |data| take::decode(data).is_ok_and(|c| !c.frames.is_empty()),
    },
    Target {
        name: "recordings",
        run: recordings,
        accepts: |data| {
            data.split_first().is_some_and(|(&selector, rest)| {
                take::load_bytes(&recording_name(selector), rest).is_ok()
            })
        },
    },
    Target {
        name: "model_check",
        run: model_check,
        accepts: |data| {
            bridge::show::library::check_model(data, shared::avatar::NEVER_STOP).is_ok()
        },
    },
];

/// Looks a target up by name.
pub fn target(name: &str) -> Option<&'static Target> {
    TARGETS.iter().find(|t| t.name == name)
}

/// Protocol messages in the binary form, as the bridge and the pages read them.
pub fn protocol_binary(data: &[u8]) {
    fn round_trip<M: Message + Debug>(data: &[u8]) {
        let Ok(msg) = M::decode(data) else { return };
        let bytes = msg.encode();
        let again = M::decode(&bytes)
            .unwrap_or_else(|err| panic!("{msg:?} encodes to bytes that do not decode: {err}"));
        assert_eq!(again.encode(), bytes, "{msg:?} encodes differently twice");
    }
    round_trip::<ClientMsg>(data);
    round_trip::<ServerMsg>(data);
}

/// Protocol messages in the JSON form.
pub fn protocol_json(data: &[u8]) {
    fn round_trip<M: Message + Debug>(text: &str) {
        let Ok(msg) = M::from_json(text) else { return };
        let json = msg.to_json();
        let again = M::from_json(&json)
            .unwrap_or_else(|err| panic!("{msg:?} writes JSON that does not read: {err}\n{json}"));
        assert_eq!(again.to_json(), json, "{msg:?} writes different JSON twice");
        // The binary form carries the same message.
        let bytes = msg.encode();
        M::decode(&bytes)
            .unwrap_or_else(|err| panic!("{msg:?} from JSON does not decode as binary: {err}"));
    }
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    round_trip::<ClientMsg>(text);
    round_trip::<ServerMsg>(text);
}

/// Up to 64 commands, postcard-encoded one after another (as a dashboard sends them).
fn commands(data: &[u8]) -> Vec<Command> {
    let mut rest = data;
    let mut commands = Vec::new();
    while commands.len() < 64 {
        let Ok((command, tail)) = postcard::take_from_bytes::<Command>(rest) else {
            break;
        };
        commands.push(command);
        rest = tail;
    }
    commands
}

/// Commands against a show with libraries (a good and a broken model and take).
pub fn show_commands(data: &[u8]) {
    let mut state = seeds::show_with_libraries();
    for command in commands(data) {
        let before = state.clone();
        match state.apply(&command) {
            Err(err) => assert_eq!(state, before, "{command:?} was refused ({err}) but changed"),
            Ok(_) => {
                if let Err(err) = state.validate() {
                    panic!("{command:?} was accepted into a show that is not valid: {err}");
                }
                assert_eq!(state.revision, before.revision.wrapping_add(1));
            }
        }
    }
    // What the bridge saves after these commands, it reads back as the same show.
    let saved = SavedShow::new(seeds::TOKEN.to_owned(), state.clone());
    let text = saved
        .to_json()
        .unwrap_or_else(|err| panic!("the show cannot be written: {err}"));
    let loaded = show_file_at()
        .parse(text.clone().into_bytes())
        .unwrap_or_else(|err| panic!("the saved show does not read back: {err}\n{text}"));
    // Except what the file does not keep: a measurement of the cameras, a walk or a take fused
    // again, under way.
    let mut kept = state;
    kept.camera_measure = None;
    kept.node_walk = None;
    kept.fuse_again = None;
    assert_eq!(loaded.show, kept, "the show changed through its file");
}

fn show_file_at() -> ShowFile {
    ShowFile::new(PathBuf::from("show.json"))
}

/// Show files, as a restart reads whatever is on disk.
pub fn show_file(data: &[u8]) {
    let file = show_file_at();
    let Ok(saved) = file.parse(data.to_vec()) else {
        return;
    };
    let text = saved
        .to_json()
        .unwrap_or_else(|err| panic!("a show that was read cannot be written: {err}"));
    let again = file
        .parse(text.clone().into_bytes())
        .unwrap_or_else(|err| panic!("a show that was read writes a file that does not: {err}"));
    let text_again = again
        .to_json()
        .unwrap_or_else(|err| panic!("the show cannot be written twice: {err}"));
    assert_eq!(
        text_again, text,
        "the show file changes each time it is saved"
    );
}

/// Takes, as a replay reads them.
pub fn take_reader(data: &[u8]) {
    let Ok(contents) = take::decode(data) else {
        return;
    };
    assert_frames_usable("a take", &contents.frames);
    let mut bytes = take::header();
    for frame in &contents.frames {
        bytes.extend_from_slice(&take::encode_record(frame));
    }
    let again = take::decode(&bytes)
        .unwrap_or_else(|err| panic!("frames read from a take write a take that does not: {err}"));
    assert_eq!(again.truncated_tail_bytes, 0);
    assert!(
        again.frames == contents.frames,
        "frames changed through a take"
    );
}

/// The file name a recording is read under: the first byte of a `recordings` input picks it.
fn recording_name(selector: u8) -> PathBuf {
    const NAMES: [&str; 5] = [
        "a.take",
        "kinectron.json",
        "ntu.skeleton",
        "kinect.csv",
        "other.txt",
    ];
    PathBuf::from(NAMES[usize::from(selector) % NAMES.len()])
}

/// Any recording (a take or another program's), through the detection and each importer.
pub fn recordings(data: &[u8]) {
    let Some((&selector, rest)) = data.split_first() else {
        return;
    };
    if let Ok(frames) = take::load_bytes(&recording_name(selector), rest) {
        assert!(!frames.is_empty(), "a recording was read with no frames");
        assert_frames_usable("a recording", &frames);
    }
    // Each importer directly, whatever the detection would have said: no panic, whatever the
    // text. (Their frames are checked by the detection's caller above.)
    let Ok(text) = std::str::from_utf8(rest) else {
        return;
    };
    let _ = match selector / 5 % 4 {
        0 => import::kinectron::parse(text),
        1 => import::azure::parse(text),
        2 => import::ntu::parse(text),
        _ => import::kinect_csv::parse(text),
    };
    let _ = import::import(Path::new("any"), rest);
}

fn assert_frames_usable(what: &str, frames: &[RawFrame]) {
    for (index, frame) in frames.iter().enumerate() {
        if let Err(err) = frame.check() {
            panic!("{what} yielded frame {index}, which is not usable: {err}");
        }
    }
}

/// Model files, as an upload or the library scan checks them.
pub fn model_check(data: &[u8]) {
    if bridge::show::library::check_model(data, shared::avatar::NEVER_STOP).is_err() {
        return;
    }
    // Accepted: the stage will load it and pose it every frame. Its matrices must be numbers.
    let model = AvatarModel::load(data, &|_| None)
        .unwrap_or_else(|err| panic!("the check accepted a model the loader refuses: {err}"));
    for pose in [
        HumanoidPose::rest(glam::Vec3::new(0.0, 0.9, 2.0)),
        seeds::arms_forward_pose(),
    ] {
        for (mesh, palette) in model.palettes(&pose, 0.9).iter().enumerate() {
            if let Some(joint) = palette.iter().position(|m| !m.is_finite()) {
                panic!("an accepted model poses mesh {mesh} joint {joint} to a non-finite matrix");
            }
        }
    }
}
