//! Base colour textures of a model. Natively (feature `decode-textures`) they are decoded with
//! `image` (PNG and JPEG, the two glTF allows) and shrunk to at most 2048 pixels a side, what
//! every WebGL2 device holds; the bridge checks uploads that way. In the browser the page's own
//! decoder does it (faster, off the main thread, and 145 kB less wasm), so there they stay
//! encoded, checked only to be PNG or JPEG.

use base64::Engine as _;

use super::AvatarError;
use super::rig::ExternalLoader;

/// The largest texture side kept; larger ones are shrunk.
pub const MAX_TEXTURE_SIDE: u32 = 2048;

/// A decoded texture: RGBA, 8 bits a channel, sRGB-encoded (as glTF stores colour).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Texture {
    /// Pixels across.
    pub width: u32,
    /// Pixels down.
    pub height: u32,
    /// `width × height × 4` bytes, rows top to bottom.
    pub rgba: Vec<u8>,
}

/// A texture as the loader leaves it.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum TextureData {
    /// Decoded (with feature `decode-textures`).
    Rgba(Texture),
    /// Still a PNG or JPEG file, for the browser to decode.
    Encoded {
        /// `image/png` or `image/jpeg`.
        mime_type: &'static str,
        /// The file's bytes.
        bytes: Vec<u8>,
    },
}

impl TextureData {
    /// The decoded pixels, if decoded.
    pub fn rgba(&self) -> Option<&Texture> {
        match self {
            Self::Rgba(texture) => Some(texture),
            Self::Encoded { .. } => None,
        }
    }
}

/// The image's bytes and what they are, from its buffer view or URI.
fn image_bytes(
    image: &gltf::Image<'_>,
    buffers: &[Vec<u8>],
    external: ExternalLoader<'_>,
) -> Result<Vec<u8>, AvatarError> {
    let index = image.index();
    let bad = |why: String| AvatarError::Parse(format!("image {index}: {why}"));
    match image.source() {
        gltf::image::Source::View { view, .. } => buffers
            .get(view.buffer().index())
            .and_then(|buffer| buffer.get(view.offset()..view.offset() + view.length()))
            .map(<[u8]>::to_vec)
            .ok_or_else(|| bad("its bytes are not in its buffer".to_owned())),
        gltf::image::Source::Uri { uri, .. } => match uri.strip_prefix("data:") {
            Some(data) => {
                let encoded = data
                    .split_once(";base64,")
                    .map(|(_, e)| e)
                    .ok_or_else(|| bad("a data URI that is not base64".to_owned()))?;
                base64::engine::general_purpose::STANDARD
                    .decode(encoded)
                    .map_err(|err| bad(err.to_string()))
            }
            None => external(uri).ok_or_else(|| AvatarError::MissingBuffer(uri.to_owned())),
        },
    }
}

/// What the bytes are, by their first bytes (a file's own `mimeType` may be missing or wrong).
fn sniff(bytes: &[u8]) -> Option<&'static str> {
    if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
        Some("image/png")
    } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
        Some("image/jpeg")
    } else {
        None
    }
}

/// Reads glTF image `image` of a file whose buffers are `buffers`.
pub fn load_image(
    image: gltf::Image<'_>,
    buffers: &[Vec<u8>],
    external: ExternalLoader<'_>,
) -> Result<TextureData, AvatarError> {
    let bytes = image_bytes(&image, buffers, external)?;
    let Some(mime_type) = sniff(&bytes) else {
        return Err(AvatarError::Parse(format!(
            "image {} is neither PNG nor JPEG",
            image.index()
        )));
    };
    decode(image.index(), mime_type, bytes)
}

/// The sizes of `images` from their headers, for [`super::limits::check_image_budget`]:
/// (image index, width, height). An image whose bytes or header cannot be read is left out
/// (the model is then drawn without it, with a warning).
#[cfg(feature = "decode-textures")]
pub fn image_sizes<'a>(
    images: impl Iterator<Item = gltf::Image<'a>>,
    buffers: &[Vec<u8>],
    external: ExternalLoader<'_>,
) -> Vec<(usize, u32, u32)> {
    images
        .filter_map(|image| {
            let bytes = image_bytes(&image, buffers, external).ok()?;
            let (width, height) = image::ImageReader::new(std::io::Cursor::new(&bytes))
                .with_guessed_format()
                .ok()?
                .into_dimensions()
                .ok()?;
            Some((image.index(), width, height))
        })
        .collect()
}

/// Without decoding here (the browser decodes), no sizes are known.
#[cfg(not(feature = "decode-textures"))]
pub fn image_sizes<'a>(
    _images: impl Iterator<Item = gltf::Image<'a>>,
    _buffers: &[Vec<u8>],
    _external: ExternalLoader<'_>,
) -> Vec<(usize, u32, u32)> {
    Vec::new()
}

#[cfg(feature = "decode-textures")]
fn decode(
    index: usize,
    _mime_type: &'static str,
    bytes: Vec<u8>,
) -> Result<TextureData, AvatarError> {
    let unreadable = |err: image::ImageError| AvatarError::Parse(format!("image {index}: {err}"));
    // The size from the header first: an 11 000² PNG of a few kB would take gigabytes decoded.
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|err| AvatarError::Parse(format!("image {index}: {err}")))?;
    let (width, height) = reader.into_dimensions().map_err(unreadable)?;
    super::limits::check_image_size(index, width, height)?;
    let mut decoded = image::load_from_memory(&bytes).map_err(unreadable)?;
    drop(bytes);
    // Shrunk as decoded, then made RGBA: one full-size picture in memory at a time, never a
    // full-size RGBA copy of a smaller format. Halved or more, each kept pixel is the mean of
    // the ones it covers (`thumbnail`: no buffer beside the result; a filtered resize keeps a
    // float RGBA copy of the picture's width, 256 MiB for an 8192² image); less, a triangle
    // filter, which does not alias.
    let (width, height) = (decoded.width(), decoded.height());
    if width.max(height) > MAX_TEXTURE_SIDE {
        let scale = MAX_TEXTURE_SIDE as f32 / width.max(height) as f32;
        let (w, h) = (
            ((width as f32 * scale) as u32).max(1),
            ((height as f32 * scale) as u32).max(1),
        );
        decoded = if scale <= 0.5 {
            decoded.thumbnail_exact(w, h)
        } else {
            decoded.resize_exact(w, h, image::imageops::FilterType::Triangle)
        };
    }
    let rgba = decoded.into_rgba8();
    let (width, height) = rgba.dimensions();
    Ok(TextureData::Rgba(Texture {
        width,
        height,
        rgba: rgba.into_raw(),
    }))
}

#[cfg(not(feature = "decode-textures"))]
fn decode(
    _index: usize,
    mime_type: &'static str,
    bytes: Vec<u8>,
) -> Result<TextureData, AvatarError> {
    Ok(TextureData::Encoded { mime_type, bytes })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_and_jpeg_are_told_apart_by_their_bytes() {
        assert_eq!(sniff(b"\x89PNG\r\n\x1a\n...."), Some("image/png"));
        assert_eq!(sniff(&[0xFF, 0xD8, 0xFF, 0xE0]), Some("image/jpeg"));
        assert_eq!(sniff(b"GIF89a"), None);
        assert_eq!(sniff(b""), None);
    }
}
