// The seed's skeleton view: lit cubes at the joints (instanced) and lines along the bones.
// One uniform block, no storage buffers: the same shader runs on WebGPU and WebGL2.
// `Globals`, `globals` and `encoded` come from common.wgsl.

struct VsOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) color: vec4<f32>,
};

@vertex
fn vs_cube(
    @location(0) corner: vec3<f32>,
    @location(1) normal: vec3<f32>,
    @location(2) centre: vec3<f32>,
    @location(3) half_size: f32,
    @location(4) color: vec4<f32>,
) -> VsOut {
    var out: VsOut;
    let world = centre + corner * half_size;
    let light = 0.4 + 0.6 * max(dot(normal, normalize(globals.key_light.xyz)), 0.0);
    out.clip = globals.clip_from_world * vec4<f32>(world, 1.0);
    out.color = vec4<f32>(color.rgb * light, color.a);
    return out;
}

@vertex
fn vs_line(@location(0) position: vec3<f32>, @location(1) color: vec4<f32>) -> VsOut {
    var out: VsOut;
    out.clip = globals.clip_from_world * vec4<f32>(position, 1.0);
    out.color = color;
    return out;
}

@fragment
fn fs_main(in: VsOut) -> @location(0) vec4<f32> {
    return encoded(in.color.rgb, in.color.a);
}
