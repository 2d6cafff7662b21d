//! The show PC packages (`cargo xtask dist`, made by `cargo xtask test` from the binaries the
//! tests build, in `KEHASTUS_DIST_DIR`): each unpacked by another program's unpacker (GNU tar,
//! Python's zipfile) into a clean folder, and the stage served from it, the Windows one under
//! Wine, where its log-on tasks are registered and removed too.

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use integration_tests::{http, http_bytes, temp_dir};

/// The packages' folder, or `None` (said) when they were not made and the run does not require
/// them (`KEHASTUS_REQUIRE_WINE=1`, which CI sets with the packages, makes it an error).
fn dist_dir() -> anyhow::Result<Option<PathBuf>> {
    let dir = std::env::var_os("KEHASTUS_DIST_DIR").map(PathBuf::from);
    let required = std::env::var("KEHASTUS_REQUIRE_WINE").is_ok_and(|v| v == "1");
    match (dir.filter(|d| d.is_dir()), required) {
        (Some(dir), _) => Ok(Some(dir)),
        (None, true) => anyhow::bail!(
            "this test must run, but KEHASTUS_DIST_DIR names no folder of packages \
             (cargo xtask test makes them)"
        ),
        (None, false) => {
            eprintln!("skipping: no packages in KEHASTUS_DIST_DIR (cargo xtask dist)");
            Ok(None)
        }
    }
}

/// The one archive in `dir` whose name ends with `end`.
fn archive(dir: &Path, end: &str) -> anyhow::Result<PathBuf> {
    let found: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.to_string_lossy().ends_with(end))
        .collect();
    anyhow::ensure!(
        found.len() == 1,
        "{} packages ending {end} in {}: {found:?}",
        found.len(),
        dir.display()
    );
    Ok(found[0].clone())
}

/// The one folder an archive unpacked into.
fn unpacked_folder(into: &Path) -> anyhow::Result<PathBuf> {
    let folders: Vec<PathBuf> = std::fs::read_dir(into)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    anyhow::ensure!(
        folders.len() == 1 && folders[0].is_dir(),
        "a package must unpack into one folder, not {folders:?}"
    );
    Ok(folders[0].clone())
}

fn free_port() -> anyhow::Result<u16> {
    let listener = std::net::TcpListener::bind("127.0.0.1:0")?;
    Ok(listener.local_addr()?.port())
}

/// What a package must hold, and the stage and dashboard served from it on `port`.
async fn serves_the_pages(folder: &Path, port: u16, within: Duration) -> anyhow::Result<()> {
    for file in [
        "README.txt",
        "PACKAGE",
        "www/stage.html",
        "www/operator.html",
        "www/pkg/stage.js",
        "www/pkg/operator.js",
    ] {
        anyhow::ensure!(folder.join(file).is_file(), "the package has no {file}");
    }
    anyhow::ensure!(
        !folder.join("www/package-lock.json").exists(),
        "npm's bookkeeping was packaged"
    );
    let base = format!("http://127.0.0.1:{port}");
    let started = Instant::now();
    loop {
        match http("GET", &format!("{base}/healthz"), &[], &[]).await {
            Ok((200, _)) => break,
            _ if started.elapsed() < within => tokio::time::sleep(Duration::from_millis(250)).await,
            other => anyhow::bail!("the packaged bridge never answered: {other:?}"),
        }
    }
    let (status, page) = http("GET", &format!("{base}/"), &[], &[]).await?;
    anyhow::ensure!(
        status == 200 && page.contains("stage"),
        "the stage page: {status}"
    );
    let (status, _) = http("GET", &format!("{base}/operator"), &[], &[]).await?;
    anyhow::ensure!(status == 200, "the dashboard page: {status}");
    // The stage's loader and its bundle, byte for byte what was packaged.
    let loader = http_bytes(&format!("{base}/pkg/stage.js"), &[]).await?;
    anyhow::ensure!(loader == std::fs::read(folder.join("www/pkg/stage.js"))?);
    Ok(())
}

#[tokio::test]
async fn the_linux_tarball_serves_the_stage_from_a_clean_folder_and_opens_it() -> anyhow::Result<()>
{
    let Some(dist) = dist_dir()? else {
        return Ok(());
    };
    let tarball = archive(&dist, "-linux-x86_64.tar.gz")?;
    let dir = temp_dir("dist-linux");
    let into = dir.join("unpacked");
    std::fs::create_dir_all(&into)?;
    let status = std::process::Command::new("tar")
        .arg("-xzf")
        .arg(&tarball)
        .arg("-C")
        .arg(&into)
        .status()?;
    anyhow::ensure!(
        status.success(),
        "tar could not unpack {}",
        tarball.display()
    );
    let folder = unpacked_folder(&into)?;
    let exe = folder.join("kehastus");
    {
        use std::os::unix::fs::PermissionsExt as _;
        let mode = std::fs::metadata(&exe)?.permissions().mode();
        anyhow::ensure!(
            mode & 0o111 == 0o111,
            "the bridge is not executable: {mode:o}"
        );
    }
    // Started from another folder, as a desktop's launcher would, with a "browser" that notes
    // the address it was given: a package opens the stage by itself.
    let elsewhere = dir.join("elsewhere");
    std::fs::create_dir_all(&elsewhere)?;
    let opened = dir.join("opened.txt");
    let browser = dir.join("browser.sh");
    std::fs::write(
        &browser,
        format!("#!/bin/sh\necho \"$1\" > '{}'\n", opened.display()),
    )?;
    {
        use std::os::unix::fs::PermissionsExt as _;
        std::fs::set_permissions(&browser, std::fs::Permissions::from_mode(0o755))?;
    }
    let port = free_port()?;
    let mut bridge = tokio::process::Command::new(&exe)
        .current_dir(&elsewhere)
        .args(["--bind", "127.0.0.1", "--port", &port.to_string()])
        .env("KEHASTUS_BROWSER", &browser)
        .env_remove("KEHASTUS_WWW")
        .stdout(std::process::Stdio::null())
        .kill_on_drop(true)
        .spawn()?;
    serves_the_pages(&folder, port, Duration::from_secs(20)).await?;
    let deadline = Instant::now() + Duration::from_secs(10);
    while !opened.is_file() && Instant::now() < deadline {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
    let url = std::fs::read_to_string(&opened).unwrap_or_default();
    assert_eq!(
        url.trim(),
        format!("http://127.0.0.1:{port}/"),
        "the stage was not opened"
    );
    anyhow::ensure!(
        elsewhere.join("kehastus-data").is_dir(),
        "the show's data is not where it started"
    );
    bridge.kill().await?;
    Ok(())
}

#[tokio::test]
async fn the_windows_zip_serves_the_stage_under_wine_and_registers_its_tasks() -> anyhow::Result<()>
{
    let Some(dist) = dist_dir()? else {
        return Ok(());
    };
    let Some(windows) = crate::kinect2_wine::windows_dir()? else {
        return Ok(());
    };
    let zip = archive(&dist, "-windows-x86_64.zip")?;
    let dir = temp_dir("dist-windows");
    let into = dir.join("unpacked");
    let status = std::process::Command::new("python3")
        .args(["-m", "zipfile", "-e"])
        .arg(&zip)
        .arg(&into)
        .status()?;
    anyhow::ensure!(
        status.success(),
        "Python's zipfile could not unpack {}",
        zip.display()
    );
    let folder = unpacked_folder(&into)?;
    let readme = std::fs::read_to_string(folder.join("README.txt"))?;
    anyhow::ensure!(
        readme.contains("\r\n"),
        "the Windows README has Unix line ends"
    );
    // Wine 8 lacks one function Rust's standard library takes from bcryptprimitives.dll: the
    // shim goes beside the program here, never into the package (Windows has the real one).
    std::fs::copy(
        windows.join("bcryptprimitives.dll"),
        folder.join("bcryptprimitives.dll"),
    )?;
    let prefix = dir.join("wine-prefix");
    let wine = |args: &[&str]| {
        let mut command = tokio::process::Command::new("wine");
        command
            .arg(folder.join("kehastus.exe"))
            .args(args)
            .current_dir(&folder)
            .env("WINEPREFIX", &prefix)
            .env("WINEDEBUG", "-all")
            .kill_on_drop(true);
        command
    };
    let port = free_port()?;
    let started = Instant::now();
    // Through the supervisor the log-on task starts it with (a Windows child process).
    let mut bridge = wine(&[
        "--keep-running",
        "--bind",
        "127.0.0.1",
        "--port",
        &port.to_string(),
        "--no-browser",
    ])
    .stdout(std::process::Stdio::null())
    .stderr(std::process::Stdio::null())
    .spawn()?;
    serves_the_pages(&folder, port, Duration::from_secs(90)).await?;
    println!(
        "the zip's bridge served the stage under Wine {:.1} s after it started",
        started.elapsed().as_secs_f32()
    );
    anyhow::ensure!(
        folder.join("kehastus-data").is_dir(),
        "the show's data is not beside the program"
    );
    bridge.kill().await?;
    bridge.wait().await?;

    // The log-on tasks, through Wine's own schtasks and task scheduler.
    let tasks = prefix.join("drive_c/windows/system32/tasks");
    let output = wine(&[
        "--port",
        &port.to_string(),
        "service",
        "install",
        "--stage",
        "main",
    ])
    .output()
    .await?;
    let said = String::from_utf8_lossy(&output.stdout);
    anyhow::ensure!(
        output.status.success(),
        "service install failed: {said}{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for task in ["Kehastus", "Kehastus stage"] {
        let stored = std::fs::read(tasks.join(task))
            .map_err(|e| anyhow::anyhow!("no task {task:?} registered ({e}); said: {said}"))?;
        // Wine keeps a task's settings (not yet its action): ours, read from our XML.
        let stored = String::from_utf8_lossy(&stored);
        anyhow::ensure!(
            stored.contains("<ExecutionTimeLimit>PT0S</ExecutionTimeLimit>"),
            "{task}: {stored}"
        );
        anyhow::ensure!(
            stored.contains("<DisallowStartIfOnBatteries>false"),
            "{task}: {stored}"
        );
    }
    let output = wine(&["service", "uninstall"]).output().await?;
    anyhow::ensure!(output.status.success(), "service uninstall failed");
    for task in ["Kehastus", "Kehastus stage"] {
        anyhow::ensure!(
            !tasks.join(task).exists(),
            "the task {task:?} is still registered"
        );
    }
    // The supervised show was the supervisor's child: every process of the prefix goes.
    std::process::Command::new("wineserver")
        .arg("-k")
        .env("WINEPREFIX", &prefix)
        .status()?;
    Ok(())
}
