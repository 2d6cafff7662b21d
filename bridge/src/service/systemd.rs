//! The Linux side's text: a systemd user unit for the bridge and an XDG autostart entry for the
//! kiosk stage (autostart, not a unit: it runs inside the desktop session, with its display,
//! on every desktop that follows the XDG spec).

use std::path::{Path, PathBuf};

use super::ServicePlan;

/// The bridge's unit.
pub const UNIT_NAME: &str = "kehastus.service";
/// The kiosk stage's autostart entry.
pub const AUTOSTART_NAME: &str = "kehastus-stage.desktop";

/// Where the unit and the entry go under the user's configuration folder
/// (`$XDG_CONFIG_HOME`, else `~/.config`).
pub fn paths(config_home: &Path) -> (PathBuf, PathBuf) {
    (
        config_home.join("systemd").join("user").join(UNIT_NAME),
        config_home.join("autostart").join(AUTOSTART_NAME),
    )
}

/// The bridge's unit: restarted two seconds after it stops for any reason, started with the
/// user's session (and at boot once lingering is on).
pub fn unit_text(plan: &ServicePlan) -> String {
    let exec = std::iter::once(plan.exe.display().to_string())
        .chain(plan.bridge_args.iter().cloned())
        .map(|arg| quote_exec(&arg))
        .collect::<Vec<_>>()
        .join(" ");
    format!(
        "# Written by `kehastus service install`; `kehastus service uninstall` removes it.\n\
         [Unit]\n\
         Description=Kehastus: the show's bridge\n\
         \n\
         [Service]\n\
         Type=exec\n\
         WorkingDirectory={}\n\
         ExecStart={exec}\n\
         Restart=always\n\
         RestartSec=2\n\
         # The show file is written whole or not at all: a stop may kill at any moment.\n\
         TimeoutStopSec=10\n\
         \n\
         [Install]\n\
         WantedBy=default.target\n",
        quote_exec(&plan.working_dir.display().to_string())
    )
}

/// The kiosk stage's autostart entry, or `None` without one.
pub fn autostart_text(plan: &ServicePlan) -> Option<String> {
    let stage_args = plan.stage_args.as_ref()?;
    let exec = std::iter::once(plan.exe.display().to_string())
        .chain(stage_args.iter().cloned())
        .map(|arg| quote_desktop(&arg))
        .collect::<Vec<_>>()
        .join(" ");
    Some(format!(
        "# Written by `kehastus service install`; `kehastus service uninstall` removes it.\n\
         [Desktop Entry]\n\
         Type=Application\n\
         Name=Kehastus stage\n\
         Comment=The stage, fullscreen on the projector\n\
         Exec={exec}\n\
         Path={}\n\
         Terminal=false\n\
         X-GNOME-Autostart-enabled=true\n",
        plan.working_dir.display()
    ))
}

/// One argument of a unit's `ExecStart=` (systemd.syntax(7)): quoted when it must be, `\` and
/// `"` escaped, `%` and `$` doubled so they are not specifiers or variables.
fn quote_exec(arg: &str) -> String {
    let escaped = arg
        .replace('\\', "\\\\")
        .replace('"', "\\\"")
        .replace('%', "%%")
        .replace('$', "$$");
    if !arg.is_empty()
        && !arg.contains(|c: char| c.is_whitespace() || c == '"' || c == '\'' || c == ';')
    {
        escaped
    } else {
        format!("\"{escaped}\"")
    }
}

/// One argument of a desktop entry's `Exec=` (the Desktop Entry spec): quoted when it has a
/// reserved character, `"`, `` ` ``, `$` and `\` escaped inside the quotes, `%` doubled; and the
/// entry's own string escaping doubles each `\` once more.
fn quote_desktop(arg: &str) -> String {
    const RESERVED: &str = " \t\n\"'\\><~|&;$*?#()`";
    let arg = arg.replace('%', "%%");
    if !arg.is_empty() && !arg.contains(|c| RESERVED.contains(c)) {
        return arg;
    }
    let mut quoted = String::from("\"");
    for c in arg.chars() {
        if matches!(c, '"' | '`' | '$' | '\\') {
            quoted.push('\\');
        }
        quoted.push(c);
    }
    quoted.push('"');
    quoted.replace('\\', "\\\\")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plan() -> ServicePlan {
        ServicePlan {
            exe: PathBuf::from("/opt/kehastus 0.1/kehastus"),
            working_dir: PathBuf::from("/home/show"),
            bridge_args: vec![
                "--data".to_owned(),
                "/home/show/the 100% show".to_owned(),
                "--no-browser".to_owned(),
            ],
            stage_args: Some(vec![
                "open-stage".to_owned(),
                "--output".to_owned(),
                "main".to_owned(),
            ]),
        }
    }

    #[test]
    fn the_unit_quotes_spaces_and_doubles_specifiers() {
        let unit = unit_text(&plan());
        assert!(
            unit.contains(
                "ExecStart=\"/opt/kehastus 0.1/kehastus\" --data \"/home/show/the 100%% show\" --no-browser\n"
            ),
            "{unit}"
        );
        assert!(unit.contains("Restart=always\n") && unit.contains("WantedBy=default.target\n"));
    }

    #[test]
    fn the_autostart_entry_quotes_as_the_desktop_spec_says() {
        let entry = autostart_text(&plan()).unwrap();
        assert!(
            entry.contains("Exec=\"/opt/kehastus 0.1/kehastus\" open-stage --output main\n"),
            "{entry}"
        );
        assert_eq!(quote_desktop(r"a\b c"), r#""a\\\\b c""#);
        assert_eq!(
            autostart_text(&ServicePlan {
                stage_args: None,
                ..plan()
            }),
            None
        );
    }
}
