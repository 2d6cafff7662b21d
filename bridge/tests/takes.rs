//! Takes end to end with the real binary: record while the show runs, `kill -9` it, and the take
//! still replays every whole frame it had written.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn a_take_survives_kill_9_and_replays() {
    let dir = std::env::temp_dir().join(format!("kehastus-take-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let take = dir.join("show.take");
    let mut bridge = Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .args(["--bind", "127.0.0.1", "--port", "0", "--data"])
        .arg(dir.join("data"))
        .arg("--record")
        .arg(&take)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Record for two seconds (about 60 frames), then kill without warning.
    let deadline = Instant::now() + Duration::from_secs(20);
    loop {
        std::thread::sleep(Duration::from_millis(100));
        let frames = bridge::take::read(&take)
            .map(|c| c.frames.len())
            .unwrap_or(0);
        if frames >= 60 || Instant::now() > deadline {
            break;
        }
    }
    Command::new("kill")
        .args(["-9", &bridge.id().to_string()])
        .status()
        .unwrap();
    bridge.wait().unwrap();

    let contents = bridge::take::read(&take).unwrap();
    assert!(
        contents.frames.len() >= 60,
        "{} frames",
        contents.frames.len()
    );
    assert!(contents.frames.iter().any(|f| !f.bodies.is_empty()));
    let times: Vec<u64> = contents
        .frames
        .iter()
        .map(|f| f.sensor_time_micros)
        .collect();
    assert!(times.windows(2).all(|w| w[1] > w[0]));

    // The killed take replays through the binary's own importer path.
    let out = dir.join("copy.take");
    let status = Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .arg("import")
        .arg(&take)
        .arg("-o")
        .arg(&out)
        .stdout(Stdio::null())
        .status()
        .unwrap();
    assert!(status.success());
    assert_eq!(bridge::take::read(&out).unwrap().frames, contents.frames);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn a_broken_recording_is_refused_with_a_reason_and_nothing_is_written() {
    let dir = std::env::temp_dir().join(format!("kehastus-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "1000,0.1,0.2\n").unwrap();
    let out = dir.join("out.take");
    let output = Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .arg("import")
        .arg(&bad)
        .arg("-o")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!output.status.success());
    let message = String::from_utf8_lossy(&output.stderr);
    assert!(message.contains("KinectReader CSV, line 1"), "{message}");
    assert!(!out.exists(), "no take is left behind");
    std::fs::remove_dir_all(&dir).ok();
}
