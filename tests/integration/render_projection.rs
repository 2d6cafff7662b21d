//! The projection pass on lavapipe, measured from outside: known pictures written into the
//! pass's picture, drawn through a projection, read back, and checked against geometry and
//! light worked out here (line fits, the diagonals' crossing, sums of two projectors' light),
//! not against the pass's own mesh or shader.

use glam::DVec2;
use shared::projection::{CornerPin, Mask, Projection, SoftEdge, TestPattern};
use web::render::projection::ProjectionPass;
use web::render::{OFFSCREEN_FORMAT, RowOrder, read_texture, target_descriptor};

use crate::render::lavapipe;

const SIZE: (u32, u32) = (320, 240);

/// `picture` (sRGB RGBA8 of [`SIZE`]) through `projection` (or `pattern`), read back.
fn mapped(
    device: &wgpu::Device,
    queue: &wgpu::Queue,
    picture: &[u8],
    projection: &Projection,
    pattern: Option<(TestPattern, &str)>,
) -> anyhow::Result<Vec<u8>> {
    let mut pass = ProjectionPass::new(device, queue, OFFSCREEN_FORMAT, OFFSCREEN_FORMAT, SIZE);
    queue.write_texture(
        pass.picture().as_image_copy(),
        picture,
        wgpu::TexelCopyBufferLayout {
            offset: 0,
            bytes_per_row: Some(SIZE.0 * 4),
            rows_per_image: Some(SIZE.1),
        },
        pass.picture().size(),
    );
    pass.set(device, queue, projection, pattern);
    let target = device.create_texture(&target_descriptor(
        "projected",
        SIZE,
        OFFSCREEN_FORMAT,
        wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
    ));
    let view = target.create_view(&wgpu::TextureViewDescriptor::default());
    pass.draw(device, queue, &view, RowOrder::TopDown);
    read_texture(device, queue, &target).map_err(anyhow::Error::msg)
}

fn picture_of(f: impl Fn(u32, u32) -> [u8; 3]) -> Vec<u8> {
    let mut rgba = Vec::with_capacity((SIZE.0 * SIZE.1 * 4) as usize);
    for y in 0..SIZE.1 {
        for x in 0..SIZE.0 {
            let [r, g, b] = f(x, y);
            rgba.extend_from_slice(&[r, g, b, 255]);
        }
    }
    rgba
}

fn pixel(rgba: &[u8], x: u32, y: u32) -> [u8; 3] {
    let i = ((y * SIZE.0 + x) * 4) as usize;
    [rgba[i], rgba[i + 1], rgba[i + 2]]
}

/// A projector's light for a signal (gamma 2.2).
fn light(signal: u8) -> f64 {
    (f64::from(signal) / 255.0).powf(2.2)
}

#[tokio::test]
async fn an_identity_projection_changes_no_pixel_and_a_pattern_shows_as_drawn() -> anyhow::Result<()>
{
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    // Every value of every channel somewhere: a hash of the position.
    let noise = picture_of(|x, y| {
        let h =
            (x.wrapping_mul(73_856_093) ^ y.wrapping_mul(19_349_663)).wrapping_mul(2_654_435_761);
        [(h >> 24) as u8, (h >> 16) as u8, (h >> 8) as u8]
    });
    let out = mapped(&device, &queue, &noise, &Projection::default(), None)?;
    let differing = out
        .chunks(4)
        .zip(noise.chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(differing, 0, "pixels changed by an identity projection");

    let pattern = web::test_pattern::pattern_rgba(TestPattern::Grid, "side", SIZE);
    let shown = mapped(
        &device,
        &queue,
        &noise,
        &Projection::default(),
        Some((TestPattern::Grid, "side")),
    )?;
    let differing = shown
        .chunks(4)
        .zip(pattern.chunks(4))
        .filter(|(a, b)| a != b)
        .count();
    assert_eq!(
        differing, 0,
        "the pattern shows instead of the stage, pixel for pixel"
    );
    Ok(())
}

/// A least-squares line `a·x + b·y = c` (|(a, b)| = 1) through `points`.
fn fit_line(points: &[DVec2]) -> (DVec2, f64) {
    let n = points.len() as f64;
    let mean = points.iter().copied().sum::<DVec2>() / n;
    let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
    for p in points {
        let d = *p - mean;
        sxx += d.x * d.x;
        sxy += d.x * d.y;
        syy += d.y * d.y;
    }
    // The normal is the eigenvector of the smaller eigenvalue of the scatter matrix.
    let angle = 0.5 * (2.0 * sxy).atan2(sxx - syy);
    let direction = DVec2::new(angle.cos(), angle.sin());
    let normal = direction.perp();
    (normal, normal.dot(mean))
}

fn crossing((n1, c1): (DVec2, f64), (n2, c2): (DVec2, f64)) -> DVec2 {
    let det = n1.perp_dot(n2);
    DVec2::new((c1 * n2.y - c2 * n1.y) / det, (n1.x * c2 - n2.x * c1) / det)
}

#[tokio::test]
async fn a_pinned_checkerboard_lands_where_perspective_puts_it() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    // Light and mid-grey squares, 8 × 6, so the picture stands out from the black around it.
    let board = picture_of(|x, y| {
        if (x / 40 + y / 40) % 2 == 0 {
            [250; 3]
        } else {
            [120; 3]
        }
    });
    let corners = [[0.12, 0.08], [0.93, 0.18], [0.8, 0.95], [0.05, 0.78]];
    let projection = Projection {
        pin: CornerPin { corners },
        ..Projection::default()
    };
    let out = mapped(&device, &queue, &board, &projection, None)?;
    let lit = |x: i64, y: i64| {
        x >= 0
            && y >= 0
            && x < i64::from(SIZE.0)
            && y < i64::from(SIZE.1)
            && pixel(&out, x as u32, y as u32)[0] > 40
    };
    let (w, h) = (f64::from(SIZE.0), f64::from(SIZE.1));
    let expected: Vec<DVec2> = corners
        .iter()
        .map(|[x, y]| DVec2::new(f64::from(*x) * w, f64::from(*y) * h))
        .collect();
    // Each side's edge, found in the picture: along lines across the side, where the light
    // starts (a pixel is lit when its centre is inside: the edge lies between two centres).
    let mut sides = Vec::new();
    for i in 0..4 {
        let (a, b) = (expected[i], expected[(i + 1) % 4]);
        let along = (b - a).normalize();
        // Clockwise corners on a y-down raster: the inside is along the side's perp.
        let inward = along.perp();
        let mut points = Vec::new();
        for k in 1..40 {
            let at = a + (b - a) * (f64::from(k) / 40.0);
            // Step from outside to inside, a tenth of a pixel at a time, across the edge.
            let mut last_out = None;
            for s in -60..60 {
                let p = at + inward * (f64::from(s) * 0.1);
                let inside = lit(p.x.floor() as i64, p.y.floor() as i64);
                if !inside {
                    last_out = Some(s);
                } else if last_out.is_some() {
                    break;
                }
            }
            if let Some(s) = last_out {
                points.push(at + inward * (f64::from(s) * 0.1 + 0.05));
            }
        }
        anyhow::ensure!(points.len() > 30, "side {i}: the edge was not found");
        sides.push(fit_line(&points));
    }
    let found: Vec<DVec2> = (0..4)
        .map(|i| crossing(sides[(i + 3) % 4], sides[i]))
        .collect();
    for (got, want) in found.iter().zip(&expected) {
        // A pixel is lit when its centre is inside: along a slanted edge that rounds either
        // way, and the fitted line finds the edge itself.
        let error = (*got - *want).length();
        eprintln!("corner {want}: found {got}, {error:.2} px off");
        assert!(error <= 0.5, "corner at {got} not {want} ({error:.2} px)");
    }
    // The picture's centre (the board's middle corner) is where the diagonals cross: a
    // projective map keeps straight lines straight; a bilinear one would put it at the mean.
    let centre = crossing(
        fit_line(&[found[0], found[2]]),
        fit_line(&[found[1], found[3]]),
    );
    let mean = found.iter().copied().sum::<DVec2>() / 4.0;
    anyhow::ensure!(
        (centre - mean).length() > 2.0,
        "the pin is too close to a parallelogram to tell perspective from bilinear"
    );
    // Where the board's colour turns over around the centre: scan the row and the column
    // through it for the change of colour.
    let change_along = |from: DVec2, step: DVec2| -> Option<DVec2> {
        let mut previous = None;
        for s in -80..80 {
            let p = from + step * (f64::from(s) * 0.25);
            let value = pixel(&out, p.x as u32, p.y as u32)[0];
            let light_square = value > 185;
            if let Some(was) = previous
                && was != light_square
            {
                return Some(p);
            }
            previous = Some(light_square);
        }
        None
    };
    // Six pixels either side of the centre, so the slant of the board's lines averages out.
    let mut middle = DVec2::ZERO;
    for (offset, step) in [
        (DVec2::new(0.0, 6.0), DVec2::X),
        (DVec2::new(0.0, -6.0), DVec2::X),
        (DVec2::new(6.0, 0.0), DVec2::Y),
        (DVec2::new(-6.0, 0.0), DVec2::Y),
    ] {
        let change = change_along(centre + offset, step)
            .ok_or_else(|| anyhow::anyhow!("no change of colour near the centre"))?;
        middle += if step == DVec2::X {
            DVec2::new(change.x / 2.0, 0.0)
        } else {
            DVec2::new(0.0, change.y / 2.0)
        };
    }
    eprintln!("board's middle at {middle}, diagonals cross at {centre}, corners' mean {mean}");
    // The board's middle lines pass within a pixel of the diagonals' crossing.
    assert!((middle - centre).length() < 1.0, "{middle} vs {centre}");
    Ok(())
}

#[tokio::test]
async fn two_blended_projectors_add_up_to_an_even_field_and_without_a_blend_show_a_seam()
-> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    let grey = picture_of(|_, _| [188; 3]);
    let overlap = 0.25;
    let edge = SoftEdge {
        width: overlap,
        ..SoftEdge::default()
    };
    let mut left = Projection::default();
    left.edges[1] = edge; // its right side
    let mut right = Projection::default();
    right.edges[3] = edge; // its left side
    let a = mapped(&device, &queue, &grey, &left, None)?;
    let b = mapped(&device, &queue, &grey, &right, None)?;
    // The two rasters side by side, overlapping by a quarter: right's column 0 falls on left's
    // column 240.
    let shift = (f64::from(SIZE.0) * (1.0 - f64::from(overlap))) as u32;
    let y = SIZE.1 / 2;
    let field = light(pixel(&a, 10, y)[0]);
    let mut worst: f64 = 0.0;
    for x in shift..SIZE.0 {
        let sum = light(pixel(&a, x, y)[0]) + light(pixel(&b, x - shift, y)[0]);
        worst = worst.max((sum / field - 1.0).abs());
    }
    eprintln!(
        "blended overlap: within {:.2} % of the field",
        worst * 100.0
    );
    assert!(
        worst <= 0.02,
        "the overlap is {:.1} % off the field",
        worst * 100.0
    );
    // Outside the overlap each projector alone gives the field.
    assert_eq!(pixel(&b, SIZE.0 - 10, y), pixel(&a, 10, y));

    let plain = mapped(&device, &queue, &grey, &Projection::default(), None)?;
    let seam = (light(pixel(&plain, SIZE.0 - 1, y)[0]) + light(pixel(&plain, 0, y)[0])) / field;
    assert!(
        seam > 1.9,
        "without a blend the overlap is twice as bright ({seam:.2})"
    );
    Ok(())
}

#[tokio::test]
async fn a_feathered_mask_darkens_its_inside_and_fades_over_its_feather() -> anyhow::Result<()> {
    let _memory = integration_tests::PROCESS_MEMORY.lock().await;
    let Some((device, queue, _)) = lavapipe().await? else {
        return Ok(());
    };
    let white = picture_of(|_, _| [255; 3]);
    let (x0, x1, y0, y1) = (0.3, 0.7, 0.25, 0.6);
    let feather = 0.08;
    let projection = Projection {
        masks: vec![Mask {
            points: vec![[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
            feather,
        }],
        ..Projection::default()
    };
    let out = mapped(&device, &queue, &white, &projection, None)?;
    let (w, h) = (f64::from(SIZE.0), f64::from(SIZE.1));
    let mut worst = 0_i32;
    for y in (0..SIZE.1).step_by(3) {
        for x in (0..SIZE.0).step_by(3) {
            // The light the mask should let through, from the box's own distance (raster
            // fractions): none inside, smoothstep over the feather.
            let (px, py) = ((f64::from(x) + 0.5) / w, (f64::from(y) + 0.5) / h);
            let dx = (f64::from(x0) - px).max(px - f64::from(x1)).max(0.0);
            let dy = (f64::from(y0) - py).max(py - f64::from(y1)).max(0.0);
            let inside = dx == 0.0 && dy == 0.0;
            let t = (dx.hypot(dy) / f64::from(feather)).min(1.0);
            let expected = if inside { 0.0 } else { t * t * (3.0 - 2.0 * t) };
            let got = i32::from(pixel(&out, x, y)[0]);
            // The pass multiplies the signal by the light; then the target encodes sRGB.
            let want = (expected * 255.0).round() as i32;
            worst = worst.max((got - want).abs());
        }
    }
    eprintln!("feathered mask: worst {worst} of 255 from the box's own light");
    assert!(worst <= 12, "the mask is {worst} of 255 off");
    assert_eq!(
        pixel(&out, SIZE.0 / 2, SIZE.1 * 2 / 5),
        [0; 3],
        "no light inside"
    );
    assert_eq!(pixel(&out, 5, 5), [255; 3], "all light far outside");
    Ok(())
}
