// Shared by every stage shader (prepended to each at build time: WGSL has no include).
// `Globals` is `web::render::view::Globals`, field for field.

struct Globals {
    clip_from_world: mat4x4<f32>,
    // xyz: toward the key light, stage space; w: its intensity.
    key_light: vec4<f32>,
    // xyz: toward the fill light; w: its intensity.
    fill_light: vec4<f32>,
    // rgb: the background at the picture's top (linear); a: the ambient light.
    background_top: vec4<f32>,
    // rgb: at its bottom; a: 1 when the target is not sRGB and the shader must encode.
    background_bottom: vec4<f32>,
    // The picture on the target, pixels: x, y, width, height.
    viewport: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

fn srgb_from_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}

// What the target stores for a linear colour.
fn encoded(c: vec3<f32>, a: f32) -> vec4<f32> {
    if (globals.background_bottom.a > 0.5) {
        return vec4<f32>(srgb_from_linear(c), a);
    }
    return vec4<f32>(c, a);
}

// The background behind a pixel (`@builtin(position)`'s y, target pixels). On a bottom-up
// target `viewport.y` is the picture's top edge counted from the bottom and `viewport.w` is
// negative (`Globals::with_rows`).
fn background_at(pixel_y: f32) -> vec3<f32> {
    let span = select(globals.viewport.w, 1.0, abs(globals.viewport.w) < 1.0);
    let t = clamp((pixel_y - globals.viewport.y) / span, 0.0, 1.0);
    return mix(globals.background_top.rgb, globals.background_bottom.rgb, t);
}

// Ambient plus the key and the fill on a surface facing `n` (unit).
fn light_on(n: vec3<f32>) -> f32 {
    let key = globals.key_light.w * max(dot(n, normalize(globals.key_light.xyz)), 0.0);
    let fill = globals.fill_light.w * max(dot(n, normalize(globals.fill_light.xyz)), 0.0);
    return globals.background_top.a + key + fill;
}
