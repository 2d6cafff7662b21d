//! A base-colour texture's mip chain, made once when the texture is uploaded. Without one, an
//! avatar a few hundred pixels tall samples a 2048² texture at scattered texels: it shimmers on
//! the projector, and every fragment misses the texture cache (on a software rasterizer that is
//! most of the avatar's cost). Each level halves the one before with a 2×2 box in linear light
//! (averaging sRGB bytes would darken every edge between light and dark), alpha linearly.

use shared::look::{linear_from_srgb, srgb_from_linear};

/// How many levels a `width`×`height` texture has down to 1×1.
pub fn level_count(width: u32, height: u32) -> u32 {
    32 - width.max(height).max(1).leading_zeros()
}

/// Level 0 (`rgba`, `width`×`height` sRGB RGBA8, tightly packed) followed by every smaller
/// level down to 1×1, as `wgpu`'s `create_texture_with_data` takes them; with the count.
/// `rgba` shorter than its size says is padded with transparent black.
pub fn mip_chain(width: u32, height: u32, rgba: &[u8]) -> (u32, Vec<u8>) {
    let (width, height) = (width.max(1), height.max(1));
    let levels = level_count(width, height);
    let base_len = (width as usize) * (height as usize) * 4;
    let mut chain = Vec::with_capacity(base_len + base_len / 3 + 4 * levels as usize);
    chain.extend_from_slice(&rgba[..rgba.len().min(base_len)]);
    chain.resize(base_len, 0);
    let to_linear: [f32; 256] = std::array::from_fn(|i| linear_from_srgb(i as u8));
    let (mut w, mut h, mut start) = (width as usize, height as usize, 0);
    for _ in 1..levels {
        let (next_w, next_h) = ((w / 2).max(1), (h / 2).max(1));
        let next_start = chain.len();
        for y in 0..next_h {
            // The two source rows (one when the level above is one row high).
            let rows = [(2 * y).min(h - 1), (2 * y + 1).min(h - 1)];
            for x in 0..next_w {
                let columns = [(2 * x).min(w - 1), (2 * x + 1).min(w - 1)];
                let mut sum = [0.0_f32; 4];
                for row in rows {
                    for column in columns {
                        let at = start + (row * w + column) * 4;
                        let texel = &chain[at..at + 4];
                        for (sum, &byte) in sum.iter_mut().zip(&texel[..3]) {
                            *sum += to_linear[usize::from(byte)];
                        }
                        sum[3] += f32::from(texel[3]) / 255.0;
                    }
                }
                let texel = [
                    srgb_byte(sum[0] / 4.0),
                    srgb_byte(sum[1] / 4.0),
                    srgb_byte(sum[2] / 4.0),
                    (sum[3] / 4.0 * 255.0).round() as u8,
                ];
                chain.extend_from_slice(&texel);
            }
        }
        (w, h, start) = (next_w, next_h, next_start);
    }
    (levels, chain)
}

/// A linear value 0..1 as an sRGB byte.
fn srgb_byte(linear: f32) -> u8 {
    (srgb_from_linear(linear) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_go_down_to_one_texel() {
        assert_eq!(level_count(1, 1), 1);
        assert_eq!(level_count(2, 2), 2);
        assert_eq!(level_count(1024, 512), 11);
        assert_eq!(level_count(3, 5), 3);
        let (levels, chain) = mip_chain(4, 2, &[0; 32]);
        // 4×2, 2×1, 1×1.
        assert_eq!((levels, chain.len()), (3, (8 + 2 + 1) * 4));
    }

    #[test]
    fn black_and_white_average_in_linear_light() {
        // A 2×2 checker of black and white: half the light, sRGB 188 (not the bytes' 128).
        let (levels, chain) = mip_chain(
            2,
            2,
            &[
                0, 0, 0, 255, 255, 255, 255, 255, //
                255, 255, 255, 0, 0, 0, 0, 0,
            ],
        );
        assert_eq!(levels, 2);
        assert_eq!(&chain[16..20], &[188, 188, 188, 128]);
    }

    #[test]
    fn an_even_colour_stays_itself_at_every_level() {
        let texel = [200, 90, 30, 255];
        let base: Vec<u8> = texel.iter().copied().cycle().take(8 * 4 * 4).collect();
        let (levels, chain) = mip_chain(8, 4, &base);
        assert_eq!(levels, 4);
        for got in chain.chunks(4) {
            assert_eq!(got, texel);
        }
    }

    #[test]
    fn odd_sizes_and_short_data_do_not_panic() {
        let (levels, chain) = mip_chain(5, 3, &[255; 10]);
        // 5×3, 2×1, 1×1.
        assert_eq!((levels, chain.len()), (3, (15 + 2 + 1) * 4));
        assert_eq!(&chain[8..12], &[255, 255, 0, 0]);
    }
}
