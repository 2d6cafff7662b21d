//! Installing on Windows: two scheduled tasks at log-on, registered with `schtasks /Create
//! /XML` (the only way to say "no time limit" and "on battery too").

use std::ffi::OsStr;
use std::path::Path;

use super::task_xml::{self, BRIDGE_TASK, STAGE_TASK, Task};
use super::{ServiceError, ServicePlan, ServiceReport, remove_file, run_tool, write_file};

fn user() -> Option<String> {
    let name = std::env::var("USERNAME").ok()?;
    Some(match std::env::var("USERDOMAIN") {
        Ok(domain) if !domain.is_empty() => format!("{domain}\\{name}"),
        _ => name,
    })
}

/// Registers `task` under `name`, through an XML file beside the show's data.
fn register(name: &str, task: &Task<'_>, xml_dir: &Path) -> Result<(), ServiceError> {
    let xml_path = xml_dir.join(format!("{name}.task.xml"));
    write_file(&xml_path, &task_xml::utf16_file(&task_xml::task_xml(task)))?;
    let result = run_tool(
        "schtasks",
        &[
            OsStr::new("/Create"),
            OsStr::new("/TN"),
            OsStr::new(name),
            OsStr::new("/XML"),
            xml_path.as_os_str(),
            OsStr::new("/F"),
        ],
        None,
    );
    remove_file(&xml_path)?;
    result.map(|_| ())
}

fn delete(name: &str) -> Result<(), ServiceError> {
    run_tool(
        "schtasks",
        &[
            OsStr::new("/Delete"),
            OsStr::new("/TN"),
            OsStr::new(name),
            OsStr::new("/F"),
        ],
        None,
    )
    .map(|_| ())
}

/// Registers the bridge's task (and the stage's, or deletes an old one). `write_only` writes
/// the tasks' XML beside the data folder instead, for `schtasks` later.
///
/// # Errors
/// `schtasks` refusing, or a file that cannot be written.
pub fn install(plan: &ServicePlan, write_only: bool) -> Result<ServiceReport, ServiceError> {
    let user = user();
    let bridge = Task {
        description: "Kehastus: the show's bridge",
        exe: &plan.exe,
        args: &plan.bridge_args,
        working_dir: &plan.working_dir,
        user: user.as_deref(),
        delay: None,
    };
    let stage = plan.stage_args.as_ref().map(|args| Task {
        description: "Kehastus: the stage, fullscreen on the projector",
        exe: &plan.exe,
        args,
        working_dir: &plan.working_dir,
        user: user.as_deref(),
        delay: Some("PT5S"),
    });
    let mut report = ServiceReport::default();
    if write_only {
        for (name, task) in
            std::iter::once((BRIDGE_TASK, &bridge)).chain(stage.iter().map(|t| (STAGE_TASK, t)))
        {
            let path = plan.working_dir.join(format!("{name}.task.xml"));
            write_file(&path, &task_xml::utf16_file(&task_xml::task_xml(task)))?;
            report.files.push(path);
        }
        report
            .notes
            .push("Written only: `schtasks /Create /TN NAME /XML FILE` registers each.".to_owned());
        return Ok(report);
    }
    register(BRIDGE_TASK, &bridge, &plan.working_dir)?;
    report.notes.push(format!(
        "The task \"{BRIDGE_TASK}\" starts the bridge when this user logs on."
    ));
    match &stage {
        Some(stage) => {
            register(STAGE_TASK, stage, &plan.working_dir)?;
            report.notes.push(format!(
                "The task \"{STAGE_TASK}\" opens the stage in kiosk mode five seconds later."
            ));
        }
        // A stage task from an earlier install goes; schtasks fails when there is none.
        None => delete(STAGE_TASK).unwrap_or(()),
    }
    report.notes.push(
        "Let Windows log this user on by itself (netplwiz) so a power cut brings the show back."
            .to_owned(),
    );
    Ok(report)
}

/// Deletes both tasks; one that is not there is said, not an error (`schtasks /Query` cannot
/// be trusted to tell first: Wine's answers yes to any name).
///
/// # Errors
/// None today; the signature is the Linux side's.
pub fn uninstall(write_only: bool) -> Result<ServiceReport, ServiceError> {
    let mut report = ServiceReport::default();
    if write_only {
        report
            .notes
            .push("Nothing to do with --write-only on Windows.".to_owned());
        return Ok(report);
    }
    for name in [BRIDGE_TASK, STAGE_TASK] {
        report.notes.push(match delete(name) {
            Ok(()) => format!("Deleted the task \"{name}\"."),
            Err(why) => format!("No task \"{name}\" deleted: {why}."),
        });
    }
    Ok(report)
}
