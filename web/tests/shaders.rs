//! Every WGSL shader of the pages parses, validates, and translates to GLSL ES 3.00: what
//! WebGL2 runs. A broken shader otherwise shows up only as a black projector.

use std::path::Path;

/// The prelude every stage shader is built with (see `web::render::stage_shader`).
const PRELUDE: &str = include_str!("../src/shaders/common.wgsl");

fn check(path: &Path) -> Result<(), String> {
    let own = std::fs::read_to_string(path).map_err(|e| e.to_string())?;
    let source = format!("{PRELUDE}{own}");
    let module = naga::front::wgsl::parse_str(&source).map_err(|e| e.emit_to_string(&source))?;
    let info = naga::valid::Validator::new(
        naga::valid::ValidationFlags::all(),
        // What WebGL2 can do: no storage buffers, no compute.
        naga::valid::Capabilities::empty(),
    )
    .validate(&module)
    .map_err(|e| e.emit_to_string(&source))?;
    for entry in &module.entry_points {
        let options = naga::back::glsl::Options {
            version: naga::back::glsl::Version::Embedded {
                version: 300,
                is_webgl: true,
            },
            ..Default::default()
        };
        let pipeline = naga::back::glsl::PipelineOptions {
            shader_stage: entry.stage,
            entry_point: entry.name.clone(),
            multiview: None,
        };
        let mut glsl = String::new();
        let mut writer = naga::back::glsl::Writer::new(
            &mut glsl,
            &module,
            &info,
            &options,
            &pipeline,
            naga::proc::BoundsCheckPolicies::default(),
        )
        .map_err(|e| format!("{}: {e}", entry.name))?;
        writer.write().map_err(|e| format!("{}: {e}", entry.name))?;
        if !glsl.contains("#version 300 es") {
            return Err(format!("{}: not GLSL ES 3.00", entry.name));
        }
    }
    Ok(())
}

#[test]
fn every_shader_validates_and_translates_to_glsl_es_300() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src/shaders");
    let mut checked = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "wgsl") && !path.ends_with("common.wgsl") {
            if let Err(err) = check(&path) {
                panic!("{}: {err}", path.display());
            }
            checked += 1;
        }
    }
    assert!(checked >= 1, "no shaders in {}", dir.display());
}

#[test]
fn a_broken_shader_is_caught() {
    let dir = std::env::temp_dir().join(format!("kehastus-shader-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("broken.wgsl");
    // A storage buffer: fine on WebGPU, impossible on WebGL2.
    std::fs::write(
        &path,
        "@group(0) @binding(0) var<storage, read> palette: array<mat4x4<f32>>;\n\
         @vertex fn vs() -> @builtin(position) vec4<f32> { return palette[0][0]; }\n",
    )
    .unwrap();
    let err = check(&path).unwrap_err();
    assert!(
        err.contains("BUFFER_STORAGE"),
        "caught for the wrong reason: {err}"
    );
    std::fs::remove_dir_all(&dir).ok();
}
