//! The dashboard's font is what `web/fonts/subset_font.py` makes of egui's Ubuntu Light, byte
//! for byte (fontTools, pinned in tests/python/requirements.txt), and its name says it is a
//! derivative, as the Ubuntu Font Licence asks: nobody edits the font by hand, and a new egui
//! font or a new fontTools shows here. `cargo xtask font` writes it again.

use integration_tests::{temp_dir, venv_python};

#[test]
fn the_dashboards_font_is_made_by_its_recipe() -> anyhow::Result<()> {
    let Some(python) = venv_python("fontTools.subset")? else {
        eprintln!("skipped: no fontTools in target/tools/python (cargo xtask test makes it)");
        return Ok(());
    };
    let root = integration_tests::repo_root();
    let fonts = root.join("web").join("fonts");
    let dir = temp_dir("font-subset");
    std::fs::create_dir_all(&dir)?;
    let source = dir.join("Ubuntu-Light.ttf");
    std::fs::write(&source, epaint_default_fonts::UBUNTU_LIGHT)?;
    let made = dir.join("made.ttf");
    let status = std::process::Command::new(&python)
        .arg(fonts.join("subset_font.py"))
        .arg(&source)
        .arg(&made)
        .status()?;
    anyhow::ensure!(status.success(), "subset_font.py failed: {status}");
    let made = std::fs::read(&made)?;
    let committed = std::fs::read(fonts.join("UbuntuLight-derivative-Kehastus.ttf"))?;
    assert!(
        made == committed,
        "web/fonts/UbuntuLight-derivative-Kehastus.ttf ({} bytes) is not what its recipe makes \
         ({} bytes): run cargo xtask font",
        committed.len(),
        made.len()
    );
    assert!(
        committed.len() * 2 < epaint_default_fonts::UBUNTU_LIGHT.len(),
        "the cut font is {} bytes, egui's {}",
        committed.len(),
        epaint_default_fonts::UBUNTU_LIGHT.len()
    );
    // The name table, read as bytes: UTF-16BE on Windows' platform.
    let name: Vec<u8> = "Ubuntu Light derivative Kehastus"
        .encode_utf16()
        .flat_map(u16::to_be_bytes)
        .collect();
    assert!(
        committed.windows(name.len()).any(|w| w == name.as_slice()),
        "the font's name does not say it is a derivative"
    );
    Ok(())
}
