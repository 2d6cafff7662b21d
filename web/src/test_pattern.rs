//! The test patterns a projector shows while it is set up, drawn on the CPU as the picture the
//! output's pin, warp, edges and masks then map (so what is set is what is seen): a grid of
//! squares, circles, colour and grey ramps, an even grey for the blend; each with the output's
//! name, so the technician knows which projector is which.

use shared::projection::TestPattern;

/// A pattern's pixels: sRGB RGBA8, row by row from the top.
pub fn pattern_rgba(pattern: TestPattern, name: &str, (width, height): (u32, u32)) -> Vec<u8> {
    let (width, height) = (width.max(1), height.max(1));
    let mut picture = Picture {
        width,
        height,
        rgba: [0, 0, 0, 255].repeat((width * height) as usize),
    };
    match pattern {
        TestPattern::Grid => grid(&mut picture),
        TestPattern::Circles => circles(&mut picture),
        TestPattern::Ramps => ramps(&mut picture),
        TestPattern::Blend => picture.fill_rect(0, 0, width, height, [128; 3]),
    }
    picture.label(name);
    picture.rgba
}

struct Picture {
    width: u32,
    height: u32,
    rgba: Vec<u8>,
}

const WHITE: [u8; 3] = [255; 3];

impl Picture {
    fn set(&mut self, x: u32, y: u32, rgb: [u8; 3]) {
        if x < self.width && y < self.height {
            let i = ((y * self.width + x) * 4) as usize;
            self.rgba[i..i + 4].copy_from_slice(&[rgb[0], rgb[1], rgb[2], 255]);
        }
    }

    fn fill_rect(&mut self, x0: u32, y0: u32, w: u32, h: u32, rgb: [u8; 3]) {
        for y in y0..(y0 + h).min(self.height) {
            for x in x0..(x0 + w).min(self.width) {
                self.set(x, y, rgb);
            }
        }
    }

    /// The output's name in white on black, at the centre, a tenth of the height tall (or as
    /// wide as fits).
    fn label(&mut self, name: &str) {
        let glyphs: Vec<[u8; 7]> = name.chars().map(glyph).collect();
        if glyphs.is_empty() {
            return;
        }
        let columns = glyphs.len() as u32 * 6 - 1;
        let scale = (self.height / 70).min(self.width * 4 / 5 / columns).max(1);
        let (w, h) = (columns * scale, 7 * scale);
        let x0 = self.width.saturating_sub(w) / 2;
        let y0 = self.height.saturating_sub(h) / 2;
        let pad = scale * 2;
        self.fill_rect(
            x0.saturating_sub(pad),
            y0.saturating_sub(pad),
            w + 2 * pad,
            h + 2 * pad,
            [0; 3],
        );
        for (i, rows) in glyphs.iter().enumerate() {
            let gx = x0 + i as u32 * 6 * scale;
            for (row, bits) in rows.iter().enumerate() {
                for column in 0..5 {
                    if bits & (0x10 >> column) != 0 {
                        let (x, y) = (gx + column * scale, y0 + row as u32 * scale);
                        self.fill_rect(x, y, scale, scale, WHITE);
                    }
                }
            }
        }
    }
}

/// White lines on black: squares of a ninth of the height from the centre out, the centre
/// cross and the picture's border thicker.
fn grid(picture: &mut Picture) {
    let (width, height) = (picture.width, picture.height);
    let cell = (height / 9).max(2);
    let thin = (height / 540).max(1);
    let (cx, cy) = (width / 2, height / 2);
    for x in 0..width {
        let line = x.abs_diff(cx) % cell < thin;
        let thick = x.abs_diff(cx) < thin * 2 || x < thin * 3 || x >= width - thin * 3;
        if line || thick {
            picture.fill_rect(x, 0, 1, height, WHITE);
        }
    }
    for y in 0..height {
        let line = y.abs_diff(cy) % cell < thin;
        let thick = y.abs_diff(cy) < thin * 2 || y < thin * 3 || y >= height - thin * 3;
        if line || thick {
            picture.fill_rect(0, y, width, 1, WHITE);
        }
    }
}

/// White rings on black: one at the centre nine tenths of the height across, one in each
/// quarter; they must look round on the surface.
fn circles(picture: &mut Picture) {
    let (width, height) = (f64::from(picture.width), f64::from(picture.height));
    let thick = (height / 360.0).max(1.5);
    let rings = [
        (0.5 * width, 0.5 * height, 0.45 * height),
        (0.25 * width, 0.25 * height, 0.2 * height),
        (0.75 * width, 0.25 * height, 0.2 * height),
        (0.25 * width, 0.75 * height, 0.2 * height),
        (0.75 * width, 0.75 * height, 0.2 * height),
    ];
    for y in 0..picture.height {
        for x in 0..picture.width {
            let (px, py) = (f64::from(x) + 0.5, f64::from(y) + 0.5);
            let on = rings
                .iter()
                .any(|(cx, cy, r)| ((px - cx).hypot(py - cy) - r).abs() < thick);
            if on {
                picture.set(x, y, WHITE);
            }
        }
    }
}

/// Four bands of ramps from black on the left (red, green, blue, white), then sixteen grey
/// steps.
fn ramps(picture: &mut Picture) {
    let (width, height) = (picture.width, picture.height);
    let band = (height / 6).max(1);
    for y in 0..height {
        let row = y / band;
        for x in 0..width {
            let level = ((u64::from(x) * 255) / u64::from(width.max(2) - 1)) as u8;
            let rgb = match row {
                0 => [level, 0, 0],
                1 => [0, level, 0],
                2 => [0, 0, level],
                3 => [level; 3],
                _ => {
                    let step = ((u64::from(x) * 16) / u64::from(width)).min(15) as u8;
                    [step * 17; 3]
                }
            };
            picture.set(x, y, rgb);
        }
    }
}

/// A 5 × 7 glyph for a character of an output's name (lower-case letters drawn as capitals,
/// digits, `-`, `_`; anything else a box), each row's five bits from the left.
fn glyph(c: char) -> [u8; 7] {
    match c.to_ascii_uppercase() {
        'A' => [0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'B' => [0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E],
        'C' => [0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E],
        'D' => [0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E],
        'E' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F],
        'F' => [0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10],
        'G' => [0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F],
        'H' => [0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11],
        'I' => [0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E],
        'J' => [0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0C],
        'K' => [0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11],
        'L' => [0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F],
        'M' => [0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11],
        'N' => [0x11, 0x11, 0x19, 0x15, 0x13, 0x11, 0x11],
        'O' => [0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'P' => [0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10],
        'Q' => [0x0E, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0D],
        'R' => [0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11],
        'S' => [0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E],
        'T' => [0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04],
        'U' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E],
        'V' => [0x11, 0x11, 0x11, 0x11, 0x11, 0x0A, 0x04],
        'W' => [0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0A],
        'X' => [0x11, 0x11, 0x0A, 0x04, 0x0A, 0x11, 0x11],
        'Y' => [0x11, 0x11, 0x11, 0x0A, 0x04, 0x04, 0x04],
        'Z' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1F],
        '0' => [0x0E, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0E],
        '1' => [0x04, 0x0C, 0x04, 0x04, 0x04, 0x04, 0x0E],
        '2' => [0x0E, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1F],
        '3' => [0x1F, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0E],
        '4' => [0x02, 0x06, 0x0A, 0x12, 0x1F, 0x02, 0x02],
        '5' => [0x1F, 0x10, 0x1E, 0x01, 0x01, 0x11, 0x0E],
        '6' => [0x06, 0x08, 0x10, 0x1E, 0x11, 0x11, 0x0E],
        '7' => [0x1F, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08],
        '8' => [0x0E, 0x11, 0x11, 0x0E, 0x11, 0x11, 0x0E],
        '9' => [0x0E, 0x11, 0x11, 0x0F, 0x01, 0x02, 0x0C],
        '-' => [0x00, 0x00, 0x00, 0x1F, 0x00, 0x00, 0x00],
        '_' => [0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1F],
        _ => [0x1F, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1F],
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(rgba: &[u8], width: u32, x: u32, y: u32) -> [u8; 3] {
        let i = ((y * width + x) * 4) as usize;
        [rgba[i], rgba[i + 1], rgba[i + 2]]
    }

    #[test]
    fn every_pattern_is_the_size_asked_opaque_and_names_its_output() {
        for pattern in TestPattern::ALL {
            let rgba = pattern_rgba(pattern, "side", (640, 360));
            assert_eq!(rgba.len(), 640 * 360 * 4);
            assert!(rgba.chunks(4).all(|p| p[3] == 255), "{pattern:?} opaque");
            // The name is white on a black box at the centre: the first glyph's top-left
            // texel ("S" starts at its second column) is lit.
            let white = rgba.chunks(4).filter(|p| p[..3] == [255; 3]).count();
            assert!(white > 0, "{pattern:?} has its name");
            let unnamed = pattern_rgba(pattern, "", (640, 360));
            assert_ne!(rgba, unnamed, "{pattern:?} shows the name");
        }
    }

    #[test]
    fn the_grid_has_lines_at_the_centre_and_border_and_the_ramps_rise() {
        let (w, h) = (1920, 1080);
        let grid = pattern_rgba(TestPattern::Grid, "", (w, h));
        assert_eq!(at(&grid, w, w / 2, 10), [255; 3], "the centre line");
        assert_eq!(at(&grid, w, 0, h / 3 + 7), [255; 3], "the border");
        assert_eq!(
            at(&grid, w, w / 2 + 60, h / 2 + 60),
            [0; 3],
            "inside a square"
        );
        assert_eq!(
            at(&grid, w, w / 2 + 120, h / 2 + 60),
            [255; 3],
            "the next line"
        );
        let ramps = pattern_rgba(TestPattern::Ramps, "", (w, h));
        let red: Vec<u8> = (0..w)
            .step_by(100)
            .map(|x| at(&ramps, w, x, 10)[0])
            .collect();
        assert!(red.windows(2).all(|p| p[0] < p[1]), "{red:?}");
        assert_eq!(at(&ramps, w, w - 1, h / 6 + 1), [0, 255, 0]);
        assert_eq!(at(&ramps, w, w - 1, h - 1), [255; 3], "the last grey step");
        assert_eq!(at(&ramps, w, 0, h - 1), [0; 3], "the first");
        let circles = pattern_rgba(TestPattern::Circles, "", (w, h));
        // The big ring crosses the centre's row at 0.45 of the height either side.
        let r = (0.45 * f64::from(h)) as u32;
        assert_eq!(at(&circles, w, w / 2 + r, h / 2), [255; 3]);
        assert_eq!(at(&circles, w, w / 2 - r, h / 2), [255; 3]);
        assert_eq!(at(&circles, w, w / 2 + r - 20, h / 2), [0; 3]);
    }
}
