// An output's picture onto its projector's raster: through the warp mesh (pin and grid, built
// on the CPU: `web::warp_mesh`), with the soft edges, the trim, the black-level lift and the
// masks. `Mapping` is `web::render::projection::MappingUniforms`, field for field. The prelude
// (`common.wgsl`) gives `srgb_from_linear`; its `globals` are not used here.

struct Mapping {
    // Per side (top, right, bottom, left): x its width (picture fraction, 0 for none), y its
    // curve (blend power), z 1 / the projector's gamma.
    edges: array<vec4<f32>, 4>,
    // rgb: colour × brightness; a: the black-level lift (signal) where no soft edge falls.
    trim: vec4<f32>,
    // x: 1 when the picture's texels hold sRGB-encoded values (decode them); y: 1 when the
    // target is not sRGB (the shader encodes); z: 1 when the target's rows run bottom-up.
    flags: vec4<f32>,
    // xy: the target's size, pixels.
    target_size: vec4<f32>,
};

@group(0) @binding(1) var<uniform> mapping: Mapping;
@group(0) @binding(2) var picture: texture_2d<f32>;
@group(0) @binding(3) var picture_sampler: sampler;
// The light the masks let through over the raster (r), top row first.
@group(0) @binding(4) var mask_light: texture_2d<f32>;

struct WarpIn {
    @location(0) clip: vec4<f32>,
    @location(1) uv: vec2<f32>,
};

struct WarpOut {
    @builtin(position) position: vec4<f32>,
    @location(0) uv: vec2<f32>,
};

@vertex
fn vs_projection(in: WarpIn) -> WarpOut {
    var out: WarpOut;
    // Into a bottom-up target the picture is turned over (`RowOrder::BottomUp`).
    let flip = select(1.0, -1.0, mapping.flags.z > 0.5);
    out.position = vec4<f32>(in.clip.x, in.clip.y * flip, in.clip.z, in.clip.w);
    out.uv = in.uv;
    return out;
}

fn linear_from_srgb(c: vec3<f32>) -> vec3<f32> {
    let low = c / 12.92;
    let high = pow((c + 0.055) / 1.055, vec3<f32>(2.4));
    return select(high, low, c <= vec3<f32>(0.04045));
}

// This side's share of the light at `distance` in from it (`shared::projection::SoftEdge::light`).
fn edge_light(distance: f32, edge: vec4<f32>) -> f32 {
    let t = clamp(distance / max(edge.x, 1e-6), 0.0, 1.0);
    let rising = 0.5 * pow(2.0 * t, edge.y);
    let falling = 1.0 - 0.5 * pow(2.0 * (1.0 - t), edge.y);
    return select(falling, rising, t < 0.5);
}

// What one side's soft edge multiplies the signal by at `distance` in from it (x), and 1 when
// the point is inside its ramp (y).
fn side_signal(distance: f32, edge: vec4<f32>) -> vec2<f32> {
    if (edge.x <= 0.0) {
        return vec2<f32>(1.0, 0.0);
    }
    let factor = pow(edge_light(distance, edge), edge.z);
    return vec2<f32>(factor, select(0.0, 1.0, distance < edge.x));
}

@fragment
fn fs_projection(in: WarpOut) -> @location(0) vec4<f32> {
    let texel = textureSample(picture, picture_sampler, in.uv).rgb;
    var pixel = in.position.xy / mapping.target_size.xy;
    if (mapping.flags.z > 0.5) {
        pixel.y = 1.0 - pixel.y;
    }
    let unmasked = textureSample(mask_light, picture_sampler, pixel).r;

    var linear = texel;
    if (mapping.flags.x > 0.5) {
        linear = linear_from_srgb(texel);
    }
    // What a projector of the signal's own gamma shows as this light, trimmed.
    var signal = srgb_from_linear(clamp(linear * mapping.trim.rgb, vec3<f32>(0.0), vec3<f32>(1.0)));

    // Soft edges multiply the signal by light^(1/gamma), so the projector's light follows the
    // ramp; the black-level lift goes only where no ramp falls.
    let top = side_signal(in.uv.y, mapping.edges[0]);
    let right = side_signal(1.0 - in.uv.x, mapping.edges[1]);
    let bottom = side_signal(1.0 - in.uv.y, mapping.edges[2]);
    let left = side_signal(in.uv.x, mapping.edges[3]);
    let factor = top.x * right.x * bottom.x * left.x;
    let in_ramp = max(max(top.y, right.y), max(bottom.y, left.y)) > 0.5;
    let lift = select(mapping.trim.a, 0.0, in_ramp);
    signal = (signal * factor + vec3<f32>(lift)) * unmasked;

    if (mapping.flags.y > 0.5) {
        return vec4<f32>(signal, 1.0);
    }
    return vec4<f32>(linear_from_srgb(signal), 1.0);
}
