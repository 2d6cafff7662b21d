//! The skinned avatars' per-draw material (`Material` in `shaders/skinned.wgsl`).

pub use crate::model_fade::Dissolve;

/// One avatar mesh's colour, fade, alpha mask and dissolve.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub struct Material {
    /// rgb: base colour (linear) times the slot's tint; a: visibility 0..1.
    pub color: [f32; 4],
    /// x: alpha cutoff (0 = opaque); y: the dissolve's threshold; z: 0 keeps the pattern's
    /// cells below the threshold, 1 those at or above it; w: 1 when it has a texture to sample.
    pub params: [f32; 4],
}

impl Material {
    /// A mesh of this colour, seen this much, cut out below this alpha, this much dissolved,
    /// textured or not.
    pub fn new(
        color: [f32; 3],
        visibility: f32,
        alpha_cutoff: f32,
        dissolve: Dissolve,
        textured: bool,
    ) -> Self {
        let (threshold, keep_above) = match dissolve {
            // Every cell is below 2.
            Dissolve::Whole => (2.0, 0.0),
            Dissolve::In(t) => (t.clamp(0.0, 1.0), 0.0),
            Dissolve::Out(t) => (t.clamp(0.0, 1.0), 1.0),
        };
        Self {
            color: [color[0], color[1], color[2], visibility],
            params: [
                alpha_cutoff,
                threshold,
                keep_above,
                if textured { 1.0 } else { 0.0 },
            ],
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
