// Shared by every stage shader (prepended to each at build time: WGSL has no include).

struct Globals {
    clip_from_world: mat4x4<f32>,
    // xyz: direction toward the light, stage space.
    light_dir: vec4<f32>,
    // x: 1 when the target is not sRGB and the shader must encode; yzw: the background colour
    // (linear).
    params: vec4<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;

fn srgb_from_linear(c: vec3<f32>) -> vec3<f32> {
    let low = c * 12.92;
    let high = 1.055 * pow(c, vec3<f32>(1.0 / 2.4)) - 0.055;
    return select(high, low, c <= vec3<f32>(0.0031308));
}
