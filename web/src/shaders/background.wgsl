// The background: one triangle over the whole picture, a vertical gradient from the top colour
// to the bottom one. `Globals`, `globals`, `background_at` and `encoded` come from common.wgsl.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
};

@vertex
fn vs_background(@builtin(vertex_index) index: u32) -> VsOut {
    // (-1,-1), (3,-1), (-1,3): covers the viewport, at the far plane.
    let x = f32((index << 1u) & 2u) * 2.0 - 1.0;
    let y = f32(index & 2u) * 2.0 - 1.0;
    var out: VsOut;
    out.clip = vec4<f32>(x, y, 1.0, 1.0);
    return out;
}

@fragment
fn fs_background(in: VsOut) -> @location(0) vec4<f32> {
    return encoded(background_at(in.clip.y), 1.0);
}
