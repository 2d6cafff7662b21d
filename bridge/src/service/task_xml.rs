//! The Windows side's text: a Task Scheduler task (version 1.2 XML, as `schtasks /Create /XML`
//! takes it) that starts a program when the user logs on, never times it out (the default is
//! three days) and keeps it on battery power.

use std::path::Path;

/// The bridge's task.
pub const BRIDGE_TASK: &str = "Kehastus";
/// The kiosk stage's task.
pub const STAGE_TASK: &str = "Kehastus stage";

/// One task's action and trigger.
#[derive(Clone, Debug)]
pub struct Task<'a> {
    /// What the Task Scheduler shows.
    pub description: &'a str,
    /// The program.
    pub exe: &'a Path,
    /// Its arguments.
    pub args: &'a [String],
    /// The folder it starts in.
    pub working_dir: &'a Path,
    /// The user whose log-on starts it (`DOMAIN\name`); any user's when `None`.
    pub user: Option<&'a str>,
    /// How long after the log-on, ISO 8601 (`PT5S`): the stage waits for the desktop.
    pub delay: Option<&'a str>,
}

/// The task's XML.
pub fn task_xml(task: &Task<'_>) -> String {
    let user = task
        .user
        .map(|u| format!("      <UserId>{}</UserId>\n", escape(u)))
        .unwrap_or_default();
    let delay = task
        .delay
        .map(|d| format!("      <Delay>{}</Delay>\n", escape(d)))
        .unwrap_or_default();
    let args = task
        .args
        .iter()
        .map(|a| quote_argument(a))
        .collect::<Vec<_>>()
        .join(" ");
    format!(
        r#"<?xml version="1.0" encoding="UTF-16"?>
<!-- Written by `kehastus service install`; `kehastus service uninstall` removes it. -->
<Task version="1.2" xmlns="http://schemas.microsoft.com/windows/2004/02/mit/task">
  <RegistrationInfo>
    <Description>{description}</Description>
  </RegistrationInfo>
  <Triggers>
    <LogonTrigger>
      <Enabled>true</Enabled>
{user}{delay}    </LogonTrigger>
  </Triggers>
  <Principals>
    <Principal id="Author">
      <LogonType>InteractiveToken</LogonType>
      <RunLevel>LeastPrivilege</RunLevel>
    </Principal>
  </Principals>
  <Settings>
    <MultipleInstancesPolicy>IgnoreNew</MultipleInstancesPolicy>
    <DisallowStartIfOnBatteries>false</DisallowStartIfOnBatteries>
    <StopIfGoingOnBatteries>false</StopIfGoingOnBatteries>
    <AllowHardTerminate>true</AllowHardTerminate>
    <StartWhenAvailable>true</StartWhenAvailable>
    <IdleSettings>
      <StopOnIdleEnd>false</StopOnIdleEnd>
      <RestartOnIdle>false</RestartOnIdle>
    </IdleSettings>
    <Enabled>true</Enabled>
    <ExecutionTimeLimit>PT0S</ExecutionTimeLimit>
    <Priority>4</Priority>
    <RestartOnFailure>
      <Interval>PT1M</Interval>
      <Count>999</Count>
    </RestartOnFailure>
  </Settings>
  <Actions Context="Author">
    <Exec>
      <Command>{exe}</Command>
      <Arguments>{args}</Arguments>
      <WorkingDirectory>{working_dir}</WorkingDirectory>
    </Exec>
  </Actions>
</Task>
"#,
        description = escape(task.description),
        exe = escape(&task.exe.display().to_string()),
        args = escape(&args),
        working_dir = escape(&task.working_dir.display().to_string()),
    )
}

/// The XML as `schtasks` reads a file best: UTF-16, little-endian, with its byte order mark
/// and Windows line ends.
pub fn utf16_file(xml: &str) -> Vec<u8> {
    let mut bytes = vec![0xFF, 0xFE];
    for unit in xml.replace('\n', "\r\n").encode_utf16() {
        bytes.extend_from_slice(&unit.to_le_bytes());
    }
    bytes
}

/// One argument as Windows programs split a command line (`CommandLineToArgvW`, the C
/// runtime): quoted when it has a space or a tab or is empty; a `"` escaped, and the
/// backslashes before it, or before the closing quote, doubled.
pub fn quote_argument(arg: &str) -> String {
    let quote = arg.is_empty() || arg.contains([' ', '\t']);
    let mut out = String::new();
    if quote {
        out.push('"');
    }
    let mut backslashes = 0;
    for c in arg.chars() {
        match c {
            '\\' => backslashes += 1,
            '"' => {
                out.extend(std::iter::repeat_n('\\', backslashes * 2 + 1));
                out.push('"');
                backslashes = 0;
            }
            _ => {
                out.extend(std::iter::repeat_n('\\', backslashes));
                out.push(c);
                backslashes = 0;
            }
        }
    }
    if quote {
        out.extend(std::iter::repeat_n('\\', backslashes * 2));
        out.push('"');
    } else {
        out.extend(std::iter::repeat_n('\\', backslashes));
    }
    out
}

fn escape(text: &str) -> String {
    text.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
        .replace('\'', "&apos;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arguments_are_quoted_as_windows_splits_them() {
        assert_eq!(quote_argument("--port"), "--port");
        assert_eq!(quote_argument(r"C:\Show Data\"), r#""C:\Show Data\\""#);
        assert_eq!(quote_argument(r#"say "hi""#), r#""say \"hi\"""#);
        assert_eq!(quote_argument(""), r#""""#);
    }

    #[test]
    fn the_file_is_utf16_with_its_mark() {
        let bytes = utf16_file("<a>\n");
        assert_eq!(&bytes[..4], &[0xFF, 0xFE, b'<', 0]);
        assert_eq!(bytes.len(), 2 + 2 * "<a>\r\n".len());
    }
}
