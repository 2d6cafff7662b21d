// Skinned avatars: one uniform palette of 256 joint matrices per avatar (16 KiB, the most a
// WebGL2 uniform binding holds), four joints per vertex, base colour factor times texture,
// alpha mask, the key and fill lights, fade toward the background behind it with the slot's
// visibility, and a screen-door dissolve for crossfading two models. `Globals`, `globals`, `light_on`, `background_at` and `encoded` come from
// common.wgsl. `Material` is `web::render::material::Material`.

struct Palette {
    stage_from_bind: array<mat4x4<f32>, 256>,
};

struct Material {
    // rgb: base colour (linear); a: visibility 0..1.
    color: vec4<f32>,
    // x: alpha cutoff (0 = opaque); y: dissolve threshold; z: 0 keeps the dither cells below
    // it, 1 those at or above it; w unused.
    params: vec4<f32>,
};

// A 4 x 4 ordered-dither (Bayer) matrix: each cell's threshold, (rank + 0.5) / 16.
fn dither_threshold(pixel: vec2<f32>) -> f32 {
    var ranks = array<f32, 16>(0.0, 8.0, 2.0, 10.0, 12.0, 4.0, 14.0, 6.0,
                               3.0, 11.0, 1.0, 9.0, 15.0, 7.0, 13.0, 5.0);
    let cell = vec2<u32>(pixel) % vec2<u32>(4u, 4u);
    return (ranks[cell.y * 4u + cell.x] + 0.5) / 16.0;
}

@group(1) @binding(0) var<uniform> palette: Palette;
@group(1) @binding(1) var<uniform> material: Material;
// sRGB texture: samples come back linear. Untextured meshes get a white one.
@group(2) @binding(0) var base_color_texture: texture_2d<f32>;
@group(2) @binding(1) var base_color_sampler: sampler;

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) normal: vec3<f32>,
    @location(1) uv: vec2<f32>,
};

@vertex
fn vs_skinned(
    @location(0) position: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) joints: vec4<u32>,
    @location(3) weights: vec4<f32>,
    @location(4) uv: vec2<f32>,
) -> VsOut {
    let skin = palette.stage_from_bind[joints.x] * weights.x
        + palette.stage_from_bind[joints.y] * weights.y
        + palette.stage_from_bind[joints.z] * weights.z
        + palette.stage_from_bind[joints.w] * weights.w;
    var out: VsOut;
    out.clip = globals.clip_from_world * (skin * vec4<f32>(position, 1.0));
    out.normal = (skin * vec4<f32>(normal, 0.0)).xyz;
    out.uv = uv;
    return out;
}

@fragment
fn fs_skinned(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let texel = textureSample(base_color_texture, base_color_sampler, in.uv);
    if (texel.a < material.params.x) {
        discard;
    }
    // The crossfade: coming in, the cells below the threshold; going out, the rest.
    let below = dither_threshold(in.clip.xy) < material.params.y;
    if (below == (material.params.z > 0.5)) {
        discard;
    }
    // The back of a two-sided face is lit as its front.
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let lit = material.color.rgb * texel.rgb * light_on(n);
    let faded = mix(background_at(in.clip.y), lit, clamp(material.color.a, 0.0, 1.0));
    return encoded(faded, 1.0);
}
