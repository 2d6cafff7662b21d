//! A set: a glTF / GLB scene of scenery (walls, trees, tables) that stands still on the stage.
//! Every mesh of the scene is moved to stage space by its node's place in the hierarchy and
//! drawn as the avatars are, with every joint's matrix the identity: one renderer, one shader.
//!
//! The file is in stage space: metres, +Y up, the floor at y = 0, the audience toward +Z (what
//! a glTF exporter writes for a scene built around the origin). A skinned mesh in a set is drawn
//! in its bind pose.

use glam::{Mat4, Vec3};

use super::mesh::{SkinnedMesh, load_skinned_meshes};
use super::rig::ExternalLoader;
use super::texture::TextureData;
use super::{AvatarError, Stop};

/// A set ready to draw.
#[derive(Clone, Debug)]
pub struct SetScene {
    /// Its meshes, stage space (rigid parts of one material merged, as for models).
    pub meshes: Vec<SkinnedMesh>,
    /// Their base colour textures.
    pub textures: Vec<TextureData>,
    /// What of the file could not be used without making the set unusable.
    pub warnings: Vec<String>,
    /// Its extent, stage metres: the lowest and the highest corner.
    pub bounds_m: [Vec3; 2],
    /// Per mesh, the palette it is drawn with: every joint the identity, so it stands where
    /// the file put it.
    pub palettes: Vec<Vec<Mat4>>,
}

impl SetScene {
    /// Reads a `.glb` or `.gltf` set (checked against the same limits as a model).
    pub fn load(bytes: &[u8], external: ExternalLoader<'_>) -> Result<Self, AvatarError> {
        Self::load_stoppable(bytes, external, super::NEVER_STOP)
    }

    /// Reads a set as [`SetScene::load`] does, giving up when `stop` says so.
    pub fn load_stoppable(
        bytes: &[u8],
        external: ExternalLoader<'_>,
        stop: Stop<'_>,
    ) -> Result<Self, AvatarError> {
        let gltf = super::limits::parse(bytes)?;
        let world = node_worlds(&gltf.document);
        let set = load_skinned_meshes(bytes, external, &world, stop)?;
        if set.meshes.is_empty() {
            return Err(AvatarError::Parse(
                "it has no triangles, so nothing would be drawn".to_owned(),
            ));
        }
        let bounds_m = set
            .meshes
            .iter()
            .flat_map(|m| &m.vertices)
            .map(|v| Vec3::from_array(v.position))
            .fold([Vec3::INFINITY, Vec3::NEG_INFINITY], |[lo, hi], p| {
                [lo.min(p), hi.max(p)]
            });
        if !bounds_m.iter().all(|c| c.is_finite()) {
            return Err(AvatarError::Parse(
                "its vertices are not all finite numbers".to_owned(),
            ));
        }
        let palettes = set
            .meshes
            .iter()
            .map(|m| vec![Mat4::IDENTITY; m.joint_nodes.len().max(1)])
            .collect();
        Ok(Self {
            palettes,
            meshes: set.meshes,
            textures: set.textures,
            warnings: set.warnings,
            bounds_m,
        })
    }

    /// Its triangles.
    pub fn triangles(&self) -> usize {
        self.meshes.iter().map(|m| m.indices.len() / 3).sum()
    }
}

/// Every node's world transform in the file's scene (the default one, else the first): parents
/// first, from the scene's roots. A node outside the scene keeps its own transform.
fn node_worlds(document: &gltf::Document) -> Vec<Mat4> {
    let local = |node: &gltf::Node<'_>| Mat4::from_cols_array_2d(&node.transform().matrix());
    let mut world: Vec<Mat4> = document.nodes().map(|n| local(&n)).collect();
    let mut seen = vec![false; world.len()];
    let scene = document
        .default_scene()
        .or_else(|| document.scenes().next());
    let mut stack: Vec<(gltf::Node<'_>, Mat4)> = scene
        .iter()
        .flat_map(gltf::Scene::nodes)
        .map(|n| (n, Mat4::IDENTITY))
        .collect();
    // Each node once, so a file whose hierarchy loops (invalid, but possible) still ends.
    while let Some((node, parent)) = stack.pop() {
        let Some(done) = seen.get_mut(node.index()) else {
            continue;
        };
        if std::mem::replace(done, true) {
            continue;
        }
        let here = parent * local(&node);
        world[node.index()] = here;
        stack.extend(node.children().map(|c| (c, here)));
    }
    world
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::studio_set::studio_set_glb;

    #[test]
    fn the_studio_set_stands_on_the_floor_where_its_nodes_put_it() {
        let set = SetScene::load(&studio_set_glb(), &|_| None).expect("loads");
        let [lo, hi] = set.bounds_m;
        // The floor's top is the stage floor; the back wall is behind the tracked area.
        assert!(lo.y > -0.2 && lo.y < 0.0, "{lo}");
        assert!(hi.y > 3.0, "{hi}");
        assert!(lo.z < -5.0, "{lo}");
        assert!(set.triangles() > 50, "{}", set.triangles());
        // The table top is lifted by its parent node: some vertex is at its height.
        let table_top = set
            .meshes
            .iter()
            .flat_map(|m| &m.vertices)
            .any(|v| (v.position[1] - 0.78).abs() < 1e-4 && v.position[0] > 1.5);
        assert!(table_top, "no vertex at the table top's height");
        for (mesh, palette) in set.meshes.iter().zip(&set.palettes) {
            assert_eq!(palette.len(), mesh.joint_nodes.len());
        }
    }

    #[test]
    fn a_scene_without_triangles_or_a_broken_file_is_refused() {
        let empty = crate::avatar::mannequin::glb_bytes(
            &serde_json::json!({"asset": {"version": "2.0"}, "scenes": [{"nodes": []}]}),
            &[],
        );
        let err = SetScene::load(&empty, &|_| None).expect_err("refused");
        assert!(err.to_string().contains("no triangles"), "{err}");
        let mut cut = studio_set_glb();
        cut.truncate(cut.len() / 2);
        assert!(SetScene::load(&cut, &|_| None).is_err());
    }
}
