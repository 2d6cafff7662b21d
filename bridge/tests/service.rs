//! `kehastus service install|uninstall` on Linux with the real binary: the unit and the kiosk
//! stage's autostart entry checked by systemd's and freedesktop's own validators, the unit's
//! `ExecStart=` (split as systemd splits it) serving the show, and the Windows task's XML read
//! by Python's XML parser, its arguments against Python's own Windows quoting.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// A validator on the `PATH`, or `None` (said) where it is not installed and the run does not
/// require it (`KEHASTUS_REQUIRE_BROWSER=1`, which `cargo xtask test` sets after installing
/// `systemd` and `desktop-file-utils`).
fn tool(name: &str) -> Option<&str> {
    let here = Command::new(name).arg("--help").output().is_ok();
    let required = std::env::var("KEHASTUS_REQUIRE_BROWSER").is_ok_and(|v| v == "1");
    assert!(here || !required, "{name} must be installed for this test");
    if !here {
        eprintln!("skipping the {name} check: it is not installed");
    }
    here.then_some(name)
}

/// One `ExecStart=` line split into words as systemd.syntax(7) says: double-quoted words,
/// `\` escapes, `%%` and `$$` undoubled (a single one is refused: systemd would expand it).
fn systemd_words(line: &str) -> Vec<String> {
    let mut words = Vec::new();
    let mut chars = line.chars().peekable();
    loop {
        while chars.peek().is_some_and(|c| c.is_whitespace()) {
            chars.next();
        }
        let Some(&first) = chars.peek() else {
            return words;
        };
        let quoted = first == '"';
        if quoted {
            chars.next();
        }
        let mut word = String::new();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted => break,
                c if c.is_whitespace() && !quoted => break,
                '\\' => word.extend(chars.next()),
                // Single, each is systemd's: a specifier (`%h` the home folder) or a variable.
                '%' | '$' => {
                    assert_eq!(chars.next(), Some(c), "an unescaped {c} in {line}");
                    word.push(c);
                }
                c => word.push(c),
            }
        }
        words.push(word);
    }
}

fn kehastus(config_home: &Path, args: &[&str]) -> anyhow::Result<(bool, String)> {
    let output = Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .args(args)
        .env("XDG_CONFIG_HOME", config_home)
        .output()?;
    Ok((
        output.status.success(),
        format!(
            "{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        ),
    ))
}

#[tokio::test]
async fn the_installed_unit_validates_and_its_command_serves_the_show() -> anyhow::Result<()> {
    let dir = common::temp_dir("service");
    let config_home = dir.join("config");
    // A data folder with a space and a per cent sign: both must survive the unit's quoting.
    let data = dir.join("the 100% show");
    let data_arg = data.display().to_string();
    let port = common::free_port([127, 0, 0, 1]);
    let port_arg = port.to_string();
    let (ok, said) = kehastus(
        &config_home,
        &[
            "--bind",
            "127.0.0.1",
            "--port",
            &port_arg,
            "--data",
            &data_arg,
            "service",
            "install",
            "--stage",
            "side",
            "--stage-position",
            "1920,0",
            "--write-only",
        ],
    )?;
    assert!(ok, "{said}");
    let unit_path = config_home.join("systemd/user/kehastus.service");
    let entry_path = config_home.join("autostart/kehastus-stage.desktop");
    assert!(said.contains(&unit_path.display().to_string()), "{said}");
    let unit = std::fs::read_to_string(&unit_path).unwrap();
    let entry = std::fs::read_to_string(&entry_path).unwrap();
    assert!(
        entry.contains("open-stage --output side --position 1920,0"),
        "{entry}"
    );

    if let Some(analyze) = tool("systemd-analyze") {
        let runtime = dir.join("runtime");
        std::fs::create_dir_all(&runtime).unwrap();
        let output = Command::new(analyze)
            .args(["verify", "--user"])
            .arg(&unit_path)
            .env("XDG_RUNTIME_DIR", &runtime)
            .env("XDG_CONFIG_HOME", &config_home)
            .output()
            .unwrap();
        let complaints = String::from_utf8_lossy(&output.stderr);
        assert!(
            output.status.success() && !complaints.contains("kehastus.service"),
            "systemd-analyze: {complaints}"
        );
    }
    if let Some(validate) = tool("desktop-file-validate") {
        let output = Command::new(validate).arg(&entry_path).output().unwrap();
        let complaints = format!(
            "{}{}",
            String::from_utf8_lossy(&output.stdout),
            String::from_utf8_lossy(&output.stderr)
        );
        assert!(
            output.status.success() && complaints.trim().is_empty(),
            "{complaints}"
        );
    }

    // The unit's command, as systemd would run it, from its working folder.
    let exec = unit
        .lines()
        .find_map(|l| l.strip_prefix("ExecStart="))
        .expect("an ExecStart line");
    let working_dir = unit
        .lines()
        .find_map(|l| l.strip_prefix("WorkingDirectory="))
        .map(|w| PathBuf::from(systemd_words(w).remove(0)))
        .expect("a WorkingDirectory line");
    let words = systemd_words(exec);
    assert_eq!(words[0], env!("CARGO_BIN_EXE_kehastus"));
    assert!(words.contains(&data_arg), "{words:?}");
    let mut bridge = tokio::process::Command::new(&words[0])
        .args(&words[1..])
        .current_dir(&working_dir)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()
        .unwrap();
    let started = Instant::now();
    loop {
        if let Ok((200, _)) = common::http_get(port, "/healthz").await {
            break;
        }
        assert!(
            started.elapsed() < Duration::from_secs(20),
            "the unit's bridge never answered"
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
    }
    assert!(
        data.join("show.json").is_file(),
        "the show is not in {}",
        data.display()
    );
    bridge.kill().await.unwrap();

    // Installed again without a stage: its entry goes; uninstalled: everything goes.
    let (ok, said) = kehastus(
        &config_home,
        &["--data", &data_arg, "service", "install", "--write-only"],
    )?;
    assert!(ok && !entry_path.exists(), "{said}");
    let (ok, said) = kehastus(&config_home, &["service", "uninstall", "--write-only"])?;
    assert!(ok && !unit_path.exists(), "{said}");
    let (ok, said) = kehastus(&config_home, &["service", "uninstall", "--write-only"])?;
    assert!(ok && said.contains("Nothing was installed"), "{said}");
    Ok(())
}

#[test]
fn the_windows_task_is_xml_whose_arguments_windows_splits_back() {
    let Some(python) = tool("python3") else {
        return;
    };
    let args: Vec<String> = [
        "--data",
        r"C:\Users\Show PC\Kehastus data\",
        "--allow-host",
        r#"say "hi" & <go>"#,
        "",
        "--no-browser",
    ]
    .map(str::to_owned)
    .to_vec();
    let task = bridge::service::task_xml::Task {
        description: "Kehastus: the show's bridge",
        exe: Path::new(r"C:\Kehastus 0.1\kehastus.exe"),
        args: &args,
        working_dir: Path::new(r"C:\Kehastus 0.1"),
        user: Some(r"SHOWPC\stage"),
        delay: Some("PT5S"),
    };
    let dir = common::temp_dir("task-xml");
    let file = dir.join("task.xml");
    std::fs::write(
        &file,
        bridge::service::task_xml::utf16_file(&bridge::service::task_xml::task_xml(&task)),
    )
    .unwrap();
    let script = r#"
import json, subprocess, sys
import xml.etree.ElementTree as ET
ns = {"t": "http://schemas.microsoft.com/windows/2004/02/mit/task"}
root = ET.parse(sys.argv[1]).getroot()
args = json.loads(sys.argv[2])
got = root.find("t:Actions/t:Exec/t:Arguments", ns).text
assert got == subprocess.list2cmdline(args), (got, subprocess.list2cmdline(args))
assert root.find("t:Actions/t:Exec/t:Command", ns).text == r"C:\Kehastus 0.1\kehastus.exe"
assert root.find("t:Settings/t:ExecutionTimeLimit", ns).text == "PT0S"
assert root.find("t:Triggers/t:LogonTrigger/t:UserId", ns).text == "SHOWPC\\stage"
print("ok")
"#;
    let output = Command::new(python)
        .args(["-c", script])
        .arg(&file)
        .arg(serde_json::to_string(&args).unwrap())
        .output()
        .unwrap();
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// The processes whose parent is `pid`, read from /proc as `ps` would.
fn children_of(pid: u32) -> Vec<u32> {
    let Ok(entries) = std::fs::read_dir("/proc") else {
        return Vec::new();
    };
    entries
        .filter_map(|e| e.ok()?.file_name().to_str()?.parse::<u32>().ok())
        .filter(|child| {
            std::fs::read_to_string(format!("/proc/{child}/stat"))
                .ok()
                .and_then(|stat| {
                    // After the command's name in parentheses: the state, then the parent.
                    let rest = &stat[stat.rfind(')')? + 1..];
                    rest.split_whitespace().nth(1)?.parse::<u32>().ok()
                })
                == Some(pid)
        })
        .collect()
}

async fn healthy(port: u16, within: Duration) -> bool {
    let started = Instant::now();
    while started.elapsed() < within {
        if let Ok((200, _)) = common::http_get(port, "/healthz").await {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    false
}

#[tokio::test]
async fn keep_running_starts_a_killed_show_again_and_stops_with_ctrl_c() -> anyhow::Result<()> {
    let dir = common::temp_dir("keep-running");
    let port = common::free_port([127, 0, 0, 1]);
    let mut supervisor = tokio::process::Command::new(env!("CARGO_BIN_EXE_kehastus"))
        .args([
            "--keep-running",
            "--bind",
            "127.0.0.1",
            "--port",
            &port.to_string(),
        ])
        .arg("--data")
        .arg(dir.join("data"))
        // Its own process group, as a terminal's: a Ctrl-C reaches both processes.
        .process_group(0)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    let supervisor_pid = supervisor.id().unwrap_or_default();
    assert!(
        healthy(port, Duration::from_secs(20)).await,
        "the show never answered"
    );
    let first = children_of(supervisor_pid);
    assert_eq!(first.len(), 1, "one show under the supervisor: {first:?}");

    // Killed, as a crash would: started again.
    let killed = Instant::now();
    assert!(
        Command::new("kill")
            .args(["-9", &first[0].to_string()])
            .status()?
            .success()
    );
    while children_of(supervisor_pid) == first {
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    assert!(
        healthy(port, Duration::from_secs(20)).await,
        "the show did not come back"
    );
    println!(
        "the show answered again {:.1} s after it was killed",
        killed.elapsed().as_secs_f32()
    );
    let second = children_of(supervisor_pid);
    assert!(
        second.len() == 1 && second != first,
        "{first:?} then {second:?}"
    );

    // Ctrl-C to the group: both stop, cleanly, and nothing is started again.
    let group = format!("-{supervisor_pid}");
    assert!(
        Command::new("kill")
            .args(["-INT", "--", &group])
            .status()?
            .success()
    );
    let status = tokio::time::timeout(Duration::from_secs(15), supervisor.wait()).await??;
    assert!(status.success(), "the supervisor ended with {status}");
    assert!(
        !Path::new(&format!("/proc/{}", second[0])).exists(),
        "the show outlived its supervisor"
    );
    Ok(())
}
