// Contact shadows: a soft dark disc on the floor under each avatar, blended over what is
// there. One instance per avatar. `Globals`, `globals` and `encoded` come from common.wgsl.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    // The corner in the disc's own units (-1..1 across).
    @location(0) local: vec2<f32>,
    @location(1) strength: f32,
};

@vertex
fn vs_shadow(
    @builtin(vertex_index) index: u32,
    @location(0) centre: vec3<f32>,
    @location(1) radius: f32,
    @location(2) strength: f32,
) -> VsOut {
    // Two triangles of a square: 0 1 2, 2 1 3.
    var corners = array<vec2<f32>, 6>(
        vec2<f32>(-1.0, -1.0), vec2<f32>(1.0, -1.0), vec2<f32>(-1.0, 1.0),
        vec2<f32>(-1.0, 1.0), vec2<f32>(1.0, -1.0), vec2<f32>(1.0, 1.0),
    );
    let corner = corners[index];
    // A hair above the floor, so that the grid's lines do not cut it.
    let world = vec3<f32>(centre.x + corner.x * radius, 0.002, centre.z + corner.y * radius);
    var out: VsOut;
    out.clip = globals.clip_from_world * vec4<f32>(world, 1.0);
    out.local = corner;
    out.strength = strength;
    return out;
}

@fragment
fn fs_shadow(in: VsOut) -> @location(0) vec4<f32> {
    let r2 = dot(in.local, in.local);
    // Dark under the feet, fading out to nothing at the rim.
    let falloff = 1.0 - smoothstep(0.0, 1.0, r2);
    let alpha = clamp(in.strength, 0.0, 1.0) * falloff;
    return encoded(vec3<f32>(0.0, 0.0, 0.0), alpha);
}
