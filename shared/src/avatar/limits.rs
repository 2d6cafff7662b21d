//! What a model may ask of whoever loads it: checked on the document before any vertex is read,
//! in one pass linear in its size, so a small hostile file cannot make the bridge (which checks
//! every upload) or a stage spend gigabytes or minutes. Real avatars stay far below these.

use super::AvatarError;

/// Nodes in a file (a VRM with spring bones has a few hundred).
pub const MAX_NODES: usize = 10_000;
/// Vertices once every node's mesh is counted (a node that reuses a mesh draws it again).
pub const MAX_INSTANCED_VERTICES: usize = 2_000_000;
/// Triangle corners, counted the same way.
pub const MAX_INSTANCED_INDICES: usize = 6_000_000;
/// Pixels of one image, before it is decoded (8192 × 8192).
pub const MAX_IMAGE_PIXELS: u64 = 8192 * 8192;
/// Pixels of all the images a model draws, before any is decoded (four at the largest, or
/// sixty-four 2048² ones): what decoding may cost in time.
pub const MAX_MODEL_IMAGE_PIXELS: u64 = 4 * MAX_IMAGE_PIXELS;
/// Pixels of a model's textures as they are kept, each shrunk to at most
/// [`super::texture::MAX_TEXTURE_SIDE`] a side (twelve 2048² textures, 192 MiB as RGBA): what
/// they may cost in memory.
pub const MAX_MODEL_TEXTURE_PIXELS: u64 = 12 * 2048 * 2048;

/// The 12-byte header of a binary glTF, then the JSON chunk's own 8-byte header.
const GLB_HEADER_BYTES: u32 = 12;
const GLB_CHUNK_HEADER_BYTES: u32 = 8;

/// Parses a `.glb`, `.gltf` or `.vrm` file and checks it against the limits: the one way a
/// model's bytes are read.
///
/// Two checks come before gltf's own, each for a bug in gltf 1.4.1 that fuzzing found: a
/// binary file's stated length (gltf subtracts its header from it unchecked: under 12 bytes
/// overflows, a panic where overflow checks are on), and the mesh's position accessors (its
/// validation indexes them unchecked: a panic in every build).
pub fn parse(bytes: &[u8]) -> Result<gltf::Gltf, AvatarError> {
    if let Some(length) = bytes
        .strip_prefix(b"glTF")
        .and_then(|rest| rest.get(4..8))
        .and_then(|field| <[u8; 4]>::try_from(field).ok())
        .map(u32::from_le_bytes)
    {
        let least = GLB_HEADER_BYTES + GLB_CHUNK_HEADER_BYTES;
        if length < least || length as usize > bytes.len() {
            return Err(AvatarError::Parse(format!(
                "its binary glTF header says it is {length} bytes, but it is {} bytes (and a \
                 binary glTF is at least {least})",
                bytes.len()
            )));
        }
    }
    let parse_error = |err: gltf::Error| AvatarError::Parse(err.to_string());
    let gltf = gltf::Gltf::from_slice_without_validation(bytes).map_err(parse_error)?;
    let root = gltf.document.as_json();
    check_position_accessors(root)?;
    // gltf's own validation, as `Gltf::from_slice` runs it, now that it cannot panic.
    let mut errors = Vec::new();
    gltf::json::validation::Validate::validate(
        root,
        root,
        gltf::json::Path::new,
        &mut |path, error| {
            errors.push((path(), error));
        },
    );
    if !errors.is_empty() {
        return Err(parse_error(gltf::Error::Validation(errors)));
    }
    check(&gltf.document)?;
    check_accessors(&gltf.document)?;
    Ok(gltf)
}

/// Every accessor the stage reads is one gltf 1.4.1's readers take for granted (they panic
/// otherwise — `unreachable!` on a component type, unchecked `count - 1` and offsets; found
/// by fuzzing): the component type and shape the glTF spec allows for its use, at least one
/// element, a stride no shorter than an element, and every element inside its buffer view.
fn check_accessors(document: &gltf::Document) -> Result<(), AvatarError> {
    use gltf::Semantic;
    use gltf::accessor::{DataType as D, Dimensions};
    let bad = |what: String| Err(AvatarError::Parse(what));
    for mesh in document.meshes() {
        for primitive in mesh.primitives() {
            let at = || format!("mesh {}, primitive {}", mesh.index(), primitive.index());
            let mut used: Vec<(String, gltf::Accessor<'_>, &[D], &[Dimensions])> = primitive
                .attributes()
                .map(|(semantic, accessor)| {
                    let (types, shapes): (&[D], &[Dimensions]) = match semantic {
                        Semantic::Positions | Semantic::Normals => (&[D::F32], &[Dimensions::Vec3]),
                        Semantic::Tangents => (&[D::F32], &[Dimensions::Vec4]),
                        Semantic::Colors(_) => (
                            &[D::U8, D::U16, D::F32],
                            &[Dimensions::Vec3, Dimensions::Vec4],
                        ),
                        Semantic::TexCoords(_) => (&[D::U8, D::U16, D::F32], &[Dimensions::Vec2]),
                        Semantic::Joints(_) => (&[D::U8, D::U16], &[Dimensions::Vec4]),
                        Semantic::Weights(_) => (&[D::U8, D::U16, D::F32], &[Dimensions::Vec4]),
                    };
                    (semantic.to_string(), accessor, types, shapes)
                })
                .collect();
            if let Some(indices) = primitive.indices() {
                used.push((
                    "indices".to_owned(),
                    indices,
                    &[D::U8, D::U16, D::U32],
                    &[Dimensions::Scalar],
                ));
            }
            for (what, accessor, types, shapes) in used {
                if !types.contains(&accessor.data_type())
                    || !shapes.contains(&accessor.dimensions())
                {
                    return bad(format!(
                        "{}: {what} is accessor {} of {:?} {:?}, which glTF does not allow for it",
                        at(),
                        accessor.index(),
                        accessor.data_type(),
                        accessor.dimensions()
                    ));
                }
                check_accessor_range(&accessor)
                    .or_else(|why| bad(format!("{}: {what} {why}", at())))?;
            }
        }
    }
    for skin in document.skins() {
        if let Some(matrices) = skin.inverse_bind_matrices() {
            if matrices.data_type() != D::F32 || matrices.dimensions() != Dimensions::Mat4 {
                return bad(format!(
                    "skin {}: its inverse bind matrices are not 4×4 floats",
                    skin.index()
                ));
            }
            check_accessor_range(&matrices).or_else(|why| {
                bad(format!(
                    "skin {}: inverse bind matrices {why}",
                    skin.index()
                ))
            })?;
        }
    }
    Ok(())
}

/// Whether `count` elements of `size` bytes, `stride` apart from `offset`, fit in `length`.
fn fits(offset: usize, stride: Option<usize>, count: usize, size: usize, length: usize) -> bool {
    let stride = stride.unwrap_or(size);
    count >= 1
        && stride >= size
        && stride
            .checked_mul(count - 1)
            .and_then(|span| span.checked_add(offset))
            .and_then(|start| start.checked_add(size))
            .is_some_and(|end| end <= length)
}

fn check_accessor_range(accessor: &gltf::Accessor<'_>) -> Result<(), String> {
    let index = accessor.index();
    let view_fits = |view: &gltf::buffer::View<'_>| {
        view.offset()
            .checked_add(view.length())
            .is_some_and(|end| end <= view.buffer().length())
    };
    if let Some(view) = accessor.view() {
        if !view_fits(&view)
            || !fits(
                accessor.offset(),
                view.stride(),
                accessor.count(),
                accessor.size(),
                view.length(),
            )
        {
            return Err(format!(
                "(accessor {index}) does not fit in its buffer view"
            ));
        }
    } else if accessor.count() == 0 {
        return Err(format!("(accessor {index}) has no elements"));
    }
    if let Some(sparse) = accessor.sparse() {
        let (indices, values, count) = (sparse.indices(), sparse.values(), sparse.count());
        let (index_view, value_view) = (indices.view(), values.view());
        let index_size = indices.index_type().size();
        if count > accessor.count()
            || !view_fits(&index_view)
            || !view_fits(&value_view)
            || !fits(
                indices.offset(),
                index_view.stride(),
                count,
                index_size,
                index_view.length(),
            )
            || !fits(
                values.offset(),
                value_view.stride(),
                count,
                accessor.size(),
                value_view.length(),
            )
        {
            return Err(format!(
                "(accessor {index}) has sparse values outside their views"
            ));
        }
    }
    Ok(())
}

/// Every primitive's `POSITION` accessor exists: gltf-json 1.4.1's validation indexes it
/// unchecked (found by fuzzing: a panic, in every build, on a one-line change to a file).
fn check_position_accessors(root: &gltf::json::Root) -> Result<(), AvatarError> {
    let accessors = root.accessors.len();
    for (mesh_index, mesh) in root.meshes.iter().enumerate() {
        for (primitive_index, primitive) in mesh.primitives.iter().enumerate() {
            let position =
                gltf::json::validation::Checked::Valid(gltf::json::mesh::Semantic::Positions);
            if let Some(index) = primitive.attributes.get(&position)
                && index.value() >= accessors
            {
                return Err(AvatarError::Parse(format!(
                    "mesh {mesh_index}, primitive {primitive_index}: POSITION is accessor {}, \
                     but the file has {accessors}",
                    index.value()
                )));
            }
        }
    }
    Ok(())
}

/// Checks `document` against the limits; the error says which and by how much.
pub fn check(document: &gltf::Document) -> Result<(), AvatarError> {
    let too_much = |what: &str, found: usize, most: usize| {
        Err(AvatarError::TooLarge(format!(
            "it has {found} {what}; at most {most} are accepted"
        )))
    };
    let nodes = document.nodes().count();
    if nodes > MAX_NODES {
        return too_much("nodes", nodes, MAX_NODES);
    }
    // Each mesh's own size, once; then once more for every node that draws it.
    let per_mesh: Vec<(usize, usize)> = document
        .meshes()
        .map(|mesh| {
            mesh.primitives()
                .fold((0usize, 0usize), |(vertices, indices), primitive| {
                    let count = primitive
                        .get(&gltf::Semantic::Positions)
                        .map_or(0, |accessor| accessor.count());
                    let corners = primitive
                        .indices()
                        .map_or(count, |accessor| accessor.count());
                    (
                        vertices.saturating_add(count),
                        indices.saturating_add(corners),
                    )
                })
        })
        .collect();
    let (mut vertices, mut indices) = (0usize, 0usize);
    for node in document.nodes() {
        if let Some((v, i)) = node.mesh().and_then(|mesh| per_mesh.get(mesh.index())) {
            vertices = vertices.saturating_add(*v);
            indices = indices.saturating_add(*i);
        }
    }
    if vertices > MAX_INSTANCED_VERTICES {
        return too_much(
            "vertices drawn (meshes counted for every node that draws them)",
            vertices,
            MAX_INSTANCED_VERTICES,
        );
    }
    if indices > MAX_INSTANCED_INDICES {
        return too_much("triangle corners drawn", indices, MAX_INSTANCED_INDICES);
    }
    Ok(())
}

/// Checks an image's size before it is decoded, from its header (PNG or JPEG).
pub fn check_image_size(index: usize, width: u32, height: u32) -> Result<(), AvatarError> {
    let pixels = u64::from(width) * u64::from(height);
    if pixels > MAX_IMAGE_PIXELS {
        return Err(AvatarError::TooLarge(format!(
            "image {index} is {width}×{height}; at most {MAX_IMAGE_PIXELS} pixels are accepted"
        )));
    }
    Ok(())
}

/// Checks the images a model draws, from their headers, before any is decoded: each within
/// [`MAX_IMAGE_PIXELS`], all within [`MAX_MODEL_IMAGE_PIXELS`], and as kept (each shrunk to
/// `max_side`) within [`MAX_MODEL_TEXTURE_PIXELS`]. `sizes` are (image index, width, height).
pub fn check_image_budget(sizes: &[(usize, u32, u32)], max_side: u32) -> Result<(), AvatarError> {
    let (mut decoded, mut kept) = (0u64, 0u64);
    for &(index, width, height) in sizes {
        check_image_size(index, width, height)?;
        decoded += u64::from(width) * u64::from(height);
        let scale = (f64::from(max_side) / f64::from(width.max(height).max(1))).min(1.0);
        let side = |n: u32| ((f64::from(n) * scale) as u64).max(1);
        kept += side(width) * side(height);
    }
    let megapixels = |n: u64| n as f64 / 1e6;
    if decoded > MAX_MODEL_IMAGE_PIXELS {
        return Err(AvatarError::TooLarge(format!(
            "its {} images hold {:.0} megapixels; a model may hold at most {:.0}",
            sizes.len(),
            megapixels(decoded),
            megapixels(MAX_MODEL_IMAGE_PIXELS)
        )));
    }
    if kept > MAX_MODEL_TEXTURE_PIXELS {
        return Err(AvatarError::TooLarge(format!(
            "its {} textures take {:.0} megapixels even shrunk to {max_side} pixels a side; a \
             model may take at most {:.0}",
            sizes.len(),
            megapixels(kept),
            megapixels(MAX_MODEL_TEXTURE_PIXELS)
        )));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::avatar::mannequin::{SLOT_COLORS, mannequin_glb};

    #[test]
    fn the_mannequin_is_well_within_and_a_huge_image_is_not() {
        let glb = mannequin_glb(SLOT_COLORS[0]);
        let gltf = gltf::Gltf::from_slice(&glb).unwrap();
        assert!(check(&gltf.document).is_ok());
        assert!(check_image_size(0, 4096, 4096).is_ok());
        let err = check_image_size(3, 11_000, 11_000).unwrap_err().to_string();
        assert!(err.contains("image 3 is 11000×11000"), "{err}");
    }

    #[test]
    fn a_model_has_a_pixel_budget_for_decoding_and_for_keeping() {
        let at = |n: usize, side: u32| -> Vec<(usize, u32, u32)> {
            (0..n).map(|i| (i, side, side)).collect()
        };
        // A real avatar's few textures, and every limit reached exactly, pass.
        assert!(check_image_budget(&at(10, 2048), 2048).is_ok());
        assert!(check_image_budget(&at(4, 8192), 2048).is_ok());
        assert!(check_image_budget(&at(12, 2048), 2048).is_ok());
        // Sixty-four of the largest images: refused before a pixel is decoded.
        let err = check_image_budget(&at(64, 8192), 2048)
            .unwrap_err()
            .to_string();
        assert!(err.contains("64 images hold 4295 megapixels"), "{err}");
        // Many small ones cost memory once kept.
        let err = check_image_budget(&at(13, 2048), 2048)
            .unwrap_err()
            .to_string();
        assert!(err.contains("13 textures take 55 megapixels"), "{err}");
        // One too large for its own limit says which.
        let err = check_image_budget(&[(0, 64, 64), (1, 9000, 9000)], 2048)
            .unwrap_err()
            .to_string();
        assert!(err.contains("image 1 is 9000×9000"), "{err}");
    }

    /// A glTF (JSON, its buffer a data URI) with `nodes` nodes, each the child of the one
    /// before (a chain) or all at the root, each drawing the same mesh of `vertices` points.
    fn hostile(nodes: usize, vertices: usize, chain: bool) -> Vec<u8> {
        use base64::Engine as _;
        let buffer = vec![0u8; vertices * 12];
        let uri = format!(
            "data:application/octet-stream;base64,{}",
            base64::engine::general_purpose::STANDARD.encode(&buffer)
        );
        let node_list: Vec<serde_json::Value> = (0..nodes)
            .map(|i| {
                let mut node = serde_json::json!({"name": format!("n{i}"), "mesh": 0});
                if chain && i + 1 < nodes {
                    node["children"] = serde_json::json!([i + 1]);
                }
                node
            })
            .collect();
        let roots: Vec<usize> = if chain { vec![0] } else { (0..nodes).collect() };
        serde_json::json!({
            "asset": {"version": "2.0"},
            "scene": 0,
            "scenes": [{"nodes": roots}],
            "nodes": node_list,
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}}]}],
            "accessors": [{"bufferView": 0, "componentType": 5126, "count": vertices, "type": "VEC3",
                           "min": [0.0, 0.0, 0.0], "max": [0.0, 0.0, 0.0]}],
            "bufferViews": [{"buffer": 0, "byteLength": buffer.len()}],
            "buffers": [{"byteLength": buffer.len(), "uri": uri}]
        })
        .to_string()
        .into_bytes()
    }

    #[test]
    fn files_that_crashed_gltf_are_refused() {
        let glb = mannequin_glb(SLOT_COLORS[0]);
        assert!(parse(&glb).is_ok());
        for length in [0_u32, 11, 19, glb.len() as u32 + 1, u32::MAX] {
            let mut lying = glb.clone();
            lying[8..12].copy_from_slice(&length.to_le_bytes());
            let err = parse(&lying)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(
                err.contains(&format!("says it is {length} bytes")),
                "{length}: {err}"
            );
        }
        // A mesh whose positions are an accessor the file does not have.
        let err = parse(
            br#"{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":3}}]}]}"#,
        )
        .err()
        .map(|e| e.to_string())
        .unwrap_or_default();
        assert!(
            err.contains("POSITION is accessor 3, but the file has 0"),
            "{err}"
        );
        // Too short to hold a length at all: gltf's own error.
        assert!(parse(b"glTF\x02\0").is_err());
    }

    #[test]
    fn hostile_files_are_refused_before_anything_is_read_and_long_chains_are_quick() {
        use crate::avatar::model::AvatarModel;
        // 3 000 nodes drawing one mesh of 1 000 vertices: 3 million drawn, from a 16 kB file.
        let instanced = hostile(3_000, 1_000, false);
        let started = std::time::Instant::now();
        let err = AvatarModel::load(&instanced, &|_| None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("3000000 vertices drawn"), "{err}");
        let too_many = hostile(MAX_NODES + 1, 3, true);
        let err = AvatarModel::load(&too_many, &|_| None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("10001 nodes"), "{err}");
        // A chain of 10 000 nodes is no humanoid, and it says so at once.
        let chain = hostile(MAX_NODES, 3, true);
        let err = AvatarModel::load(&chain, &|_| None)
            .unwrap_err()
            .to_string();
        assert!(err.contains("humanoid") || err.contains("skinned"), "{err}");
        let took = started.elapsed();
        assert!(took < std::time::Duration::from_secs(5), "{took:?}");
    }
}
