//! Model checks against the real binary (issue 35): a model that costs too much to check can
//! neither take the show down nor hold it up. The file (a small GLB whose 64 images are
//! each an 8192² PNG) uploaded four times under a 4 GiB cap; files at every image limit uploaded
//! at once and dropped into `models/` while a dashboard sends a command every 100 ms.

mod common;

use std::time::{Duration, Instant};

use common::{Bridge, client_from, command, http, memory_mib, start_bridge, start_bridge_capped};
use shared::Role;
use shared::avatar::mannequin::{SLOT_COLORS, glb_bytes, mannequin_glb};
use shared::show::Command;

/// An 8192 × 8192 PNG of one grey: a few kilobytes that decode to 64 MiB.
fn huge_png() -> anyhow::Result<Vec<u8>> {
    let side = 8192;
    let pixels = vec![128u8; side * side];
    let mut png = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new_with_quality(
        &mut png,
        image::codecs::png::CompressionType::Default,
        image::codecs::png::FilterType::Sub,
    );
    image::ImageEncoder::write_image(
        encoder,
        &pixels,
        side as u32,
        side as u32,
        image::ExtendedColorType::L8,
    )?;
    Ok(png)
}

/// The default mannequin drawn `images` times over, each copy in a material of its own whose
/// base colour is an image of its own; every image is the same 8192² PNG.
fn model_with_huge_images(images: usize) -> anyhow::Result<Vec<u8>> {
    let glb = mannequin_glb(SLOT_COLORS[0]);
    let word = |at: usize| -> anyhow::Result<usize> {
        Ok(u32::from_le_bytes(glb[at..at + 4].try_into()?) as usize)
    };
    let json_length = word(12)?;
    let mut json: serde_json::Value = serde_json::from_slice(&glb[20..20 + json_length])?;
    let bin_at = 20 + json_length;
    let bin_length = word(bin_at)?;
    let mut bin = glb[bin_at + 8..bin_at + 8 + bin_length].to_vec();
    let png = huge_png()?;
    let views = json["bufferViews"]
        .as_array_mut()
        .ok_or_else(|| anyhow::anyhow!("the mannequin has no buffer views"))?;
    let view = views.len();
    views.push(serde_json::json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": png.len()}));
    bin.extend_from_slice(&png);
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    json["buffers"][0]["byteLength"] = bin.len().into();
    let primitive = json["meshes"][0]["primitives"][0].clone();
    json["images"] = (0..images)
        .map(|_| serde_json::json!({"bufferView": view, "mimeType": "image/png"}))
        .collect();
    json["textures"] = (0..images)
        .map(|i| serde_json::json!({"source": i}))
        .collect();
    json["materials"] = (0..images)
        .map(|i| serde_json::json!({"pbrMetallicRoughness": {"baseColorTexture": {"index": i}}}))
        .collect();
    json["meshes"][0]["primitives"] = (0..images)
        .map(|i| {
            let mut copy = primitive.clone();
            copy["material"] = i.into();
            copy
        })
        .collect();
    Ok(glb_bytes(&json, &bin))
}

/// Uploads `bytes` as `models/NAME` with the token: the status and the answer, and how long it
/// took.
async fn upload(bridge: &Bridge, name: &str, bytes: &[u8]) -> (u16, String, Duration) {
    let head = format!(
        "POST /api/models?name={name} HTTP/1.1\r\nHost: 127.0.0.1\r\nAuthorization: Bearer {}\r\n\
         Content-Length: {}\r\nConnection: close\r\n\r\n",
        bridge.token,
        bytes.len()
    );
    let started = Instant::now();
    let (status, body) = http(bridge.port, &head, bytes, Duration::from_secs(60))
        .await
        .unwrap_or((0, "no answer".to_owned()));
    (status, body, started.elapsed())
}

async fn healthy(bridge: &Bridge) -> bool {
    common::http_get(bridge.port, "/healthz")
        .await
        .is_ok_and(|(status, _)| status == 200)
}

/// The crash: four uploads of the 64-image file under a 4 GiB cap used to take the
/// bridge to 2.3 GB and an abort. Each is refused at once now, before a pixel is decoded.
#[tokio::test]
async fn sixty_four_huge_images_are_refused_before_decoding_four_times_over() {
    let glb = model_with_huge_images(64).unwrap();
    println!("the file: {} kB, 64 images of 8192²", glb.len() / 1024);
    let mut bridge = start_bridge_capped("checks-cap", 4 << 30, &[])
        .await
        .unwrap();
    let before = memory_mib(bridge.pid).1;
    for n in 1..=4 {
        let (status, body, took) = upload(&bridge, &format!("huge{n}.glb"), &glb).await;
        println!("upload {n}: {status} in {took:?}: {body}");
        assert_eq!(status, 422, "{body}");
        assert!(body.contains("64 images hold 4295 megapixels"), "{body}");
        assert!(took < Duration::from_secs(2), "refused after {took:?}");
    }
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(
        bridge.child.try_wait().unwrap().is_none(),
        "the bridge ended"
    );
    assert!(healthy(&bridge).await);
    let (peak, now) = memory_mib(bridge.pid);
    println!("resident memory: {before:.0} MiB before, peak {peak:.0}, now {now:.0}");
    assert!(now < 200.0, "{now:.0} MiB after the uploads");
    assert!(peak < 300.0, "{peak:.0} MiB at the peak");
    assert!(
        common::api_state(bridge.port)
            .await
            .unwrap()
            .models
            .is_empty()
    );
}

/// Files at every image limit (four 8192² images: all a model may decode) are checked two at
/// a time however many come at once, uploaded or dropped into the folder, and the show's
/// commands are answered meanwhile.
#[tokio::test]
async fn files_at_the_image_limits_are_checked_two_at_a_time_beside_the_show() {
    let glb = model_with_huge_images(4).unwrap();
    let bridge = start_bridge("checks-limit").await.unwrap();
    let mut operator = client_from(
        [127, 0, 0, 1],
        bridge.port,
        Role::Operator,
        Some(&bridge.token),
    )
    .await
    .unwrap();
    // Four uploads at once.
    let started = Instant::now();
    let names: Vec<String> = (1..=4).map(|n| format!("limit{n}.glb")).collect();
    let uploads = names.iter().map(|name| upload(&bridge, name, &glb));
    let answers = futures_util::future::join_all(uploads).await;
    let mut took = Vec::new();
    for (status, body, time) in &answers {
        assert_eq!(*status, 201, "{body}");
        took.push(time.as_secs_f32());
    }
    let (peak, _) = memory_mib(bridge.pid);
    println!(
        "four uploads at the limits, at once: answered after {took:.2?} s; peak {peak:.0} MiB"
    );
    assert!(peak < 512.0, "{peak:.0} MiB for two checks at a time");
    // The same files copied into the folder by hand, while a dashboard works the show.
    let models = bridge.dir.join("models");
    for n in 1..=4 {
        std::fs::write(models.join(format!("dropped{n}.glb")), &glb).unwrap();
    }
    let mut slowest = Duration::ZERO;
    let mut id = 100;
    let until = Instant::now() + Duration::from_secs(30);
    let mut listed = false;
    while Instant::now() < until && !listed {
        id += 1;
        let asked = Instant::now();
        let visible = id % 2 == 0;
        let answer = command(&mut operator, id, Command::SetVisible { slot: 1, visible })
            .await
            .unwrap();
        assert_eq!(answer, Ok(()));
        slowest = slowest.max(asked.elapsed());
        tokio::time::sleep(Duration::from_millis(100)).await;
        if id % 10 == 0 {
            let state = common::api_state(bridge.port).await.unwrap();
            listed = state
                .models
                .iter()
                .filter(|m| m.name.starts_with("dropped"))
                .count()
                == 4;
        }
    }
    println!(
        "{} commands while four dropped files were checked ({:.1} s after the uploads began): \
         the slowest answered in {slowest:?}",
        id - 100,
        started.elapsed().as_secs_f32()
    );
    assert!(listed, "the dropped files were not listed within 30 s");
    assert!(
        slowest < Duration::from_millis(200),
        "a command waited {slowest:?} for the folder's checks"
    );
    let (peak, _) = memory_mib(bridge.pid);
    assert!(peak < 512.0, "{peak:.0} MiB");
}
