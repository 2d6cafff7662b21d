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
    // it, 1 those at or above it; w: 1 when there is a texture to sample.
    params: vec4<f32>,
};

// A 4 x 4 ordered-dither (Bayer) matrix's threshold for a pixel, (rank + 0.5) / 16, from the
// pixel's bits (no array: a local array costs a software rasterizer a copy per fragment).
fn bayer2(x: u32, y: u32) -> u32 {
    return 2u * ((x ^ y) & 1u) + (y & 1u);
}

fn dither_threshold(pixel: vec2<f32>) -> f32 {
    let p = vec2<u32>(pixel);
    let rank = 4u * bayer2(p.x, p.y) + bayer2(p.x >> 1u, p.y >> 1u);
    return (f32(rank) + 0.5) / 16.0;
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

// The lit colour of a fragment (`texel` its base colour texture's sample, or white).
fn shade(in: VsOut, front: bool, texel: vec4<f32>) -> vec4<f32> {
    // The back of a two-sided face is lit as its front.
    var n = normalize(in.normal);
    if (!front) {
        n = -n;
    }
    let lit = material.color.rgb * texel.rgb * light_on(n);
    // Fully seen (nearly always): no background to fade toward.
    if (material.color.a >= 1.0) {
        return encoded(lit, 1.0);
    }
    let faded = mix(background_at(in.clip.y), lit, clamp(material.color.a, 0.0, 1.0));
    return encoded(faded, 1.0);
}

fn base_texel(in: VsOut) -> vec4<f32> {
    // An untextured mesh (a set's walls, the mannequin) skips the sample: a uniform branch.
    var texel = vec4<f32>(1.0);
    if (material.params.w > 0.5) {
        texel = textureSample(base_color_texture, base_color_sampler, in.uv);
    }
    return texel;
}

// With an alpha mask or a crossfade: fragments may be discarded (which costs a rasterizer its
// early depth test, so whole opaque draws use `fs_opaque`).
@fragment
fn fs_skinned(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    let texel = base_texel(in);
    if (texel.a < material.params.x) {
        discard;
    }
    // The crossfade: coming in, the cells below the threshold; going out, the rest. (Whole
    // meshes, the threshold 2, skip it: a uniform branch.)
    if (material.params.y <= 1.0) {
        let below = dither_threshold(in.clip.xy) < material.params.y;
        if (below == (material.params.z > 0.5)) {
            discard;
        }
    }
    return shade(in, front, texel);
}

// A whole draw without an alpha mask: nothing discarded, so hidden fragments are never shaded.
@fragment
fn fs_opaque(in: VsOut, @builtin(front_facing) front: bool) -> @location(0) vec4<f32> {
    return shade(in, front, base_texel(in));
}
