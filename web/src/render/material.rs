//! The skinned avatars' per-draw material (`Material` in `shaders/skinned.wgsl`).

/// One avatar mesh's colour, fade and alpha mask.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Material {
    /// rgb: base colour (linear) times the slot's tint; a: visibility 0..1.
    pub color: [f32; 4],
    /// x: alpha cutoff (0 = opaque); yzw unused.
    pub params: [f32; 4],
}

impl Material {
    /// A mesh of this colour, seen this much, cut out below this alpha.
    pub fn new(color: [f32; 3], visibility: f32, alpha_cutoff: f32) -> Self {
        Self {
            color: [color[0], color[1], color[2], visibility],
            params: [alpha_cutoff, 0.0, 0.0, 0.0],
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_material_is_two_vec4s() {
        assert_eq!(size_of::<super::Material>(), 32);
    }
}
