//! Where each fuzzer starts: valid inputs made by the project's own writers (so they follow the
//! formats as they change), plus small hand-written files in the other programs' formats.
//! `tests/inputs.rs` checks that every seed is still accepted and writes them out for
//! `cargo xtask fuzz`.

use bridge::show::store::SavedShow;
use bridge::source::demo::DemoScene;
use bridge::take;
use glam::{Quat, Vec3};
use shared::avatar::mannequin::mannequin_glb;
use shared::filter::FilterSettings;
use shared::humanoid::{HandShape, HumanoidBone, HumanoidPose};
use shared::protocol::{
    ClientHello, ClientMsg, ClientStats, Message, PROTOCOL_VERSION, Role, ServerMsg,
};
use shared::show::{Command, ModelInfo, ShowState};
use shared::source::{SourceChoice, TakeInfo, Transport};
use shared::{SLOT_COUNT, StageFrame};

/// The operator token the seeds' show files carry.
pub const TOKEN: &str = "0123456789abcdef0123456789abcdef";

/// The seeds of the target called `name`.
pub fn for_target(name: &str) -> Vec<Vec<u8>> {
    match name {
        "protocol_binary" => client_msgs()
            .iter()
            .map(Message::encode)
            .chain(server_msgs().iter().map(Message::encode))
            .collect(),
        "protocol_json" => client_msgs()
            .iter()
            .map(|m| m.to_json().into_bytes())
            .chain(server_msgs().iter().map(|m| m.to_json().into_bytes()))
            .collect(),
        "show_commands" => command_seeds(),
        "show_file" => [
            SavedShow::new(TOKEN.to_owned(), ShowState::default()),
            SavedShow::new(TOKEN.to_owned(), show_with_libraries()),
        ]
        .iter()
        .filter_map(|s| s.to_json().ok())
        .map(String::into_bytes)
        .collect(),
        "take_reader" => vec![demo_take(3, 0), demo_take(2, 400)],
        "recordings" => vec![
            [&[0_u8][..], &demo_take(2, 0)].concat(),
            [&[1_u8][..], kinectron_snippet().as_bytes()].concat(),
            [&[0_u8][..], azure_snippet().as_bytes()].concat(),
            [&[2_u8][..], ntu_snippet().as_bytes()].concat(),
            [&[3_u8][..], csv_snippet().as_bytes()].concat(),
        ],
        "model_check" => {
            let glb = mannequin_glb([0.8, 0.3, 0.5]);
            let mut seeds = vec![glb.clone()];
            seeds.extend(gltf_with_embedded_buffer(&glb));
            seeds
        }
        _ => Vec::new(),
    }
}

/// A show with two models, two takes and two sets, one of each broken.
pub fn show_with_libraries() -> ShowState {
    let models = ["a.glb", "broken.vrm"]
        .into_iter()
        .map(|name| ModelInfo {
            name: name.to_owned(),
            size_bytes: 1000,
            problem: name.starts_with("broken").then(|| "not a glTF".to_owned()),
        })
        .collect();
    let takes = ["a.take", "broken.take"]
        .into_iter()
        .map(|name| TakeInfo {
            name: name.to_owned(),
            size_bytes: 1000,
            frames: 60,
            duration_s: 2.0,
            problem: name.starts_with("broken").then(|| "damaged".to_owned()),
            node_streams: if name == "a.take" {
                vec!["front".to_owned(), "left".to_owned()]
            } else {
                Vec::new()
            },
        })
        .collect();
    let sets = ["studio.glb", "broken.gltf"]
        .into_iter()
        .map(|name| shared::show::SetInfo {
            name: name.to_owned(),
            size_bytes: 1000,
            triangles: 96,
            problem: name.starts_with("broken").then(|| "not a glTF".to_owned()),
        })
        .collect();
    let mut show = ShowState {
        models,
        takes,
        sets,
        ..ShowState::default()
    };
    // A second output and a cue, so that the fuzzers start from a show that has them.
    let side = shared::look::StageOutput {
        framing: shared::look::FramingPreset::High.framing(),
        set: Some("studio.glb".to_owned()),
        ..shared::look::StageOutput::named("side")
    };
    show.stage_outputs.set(side).ok();
    show.slots[2].look.scale = 0.6;
    let cue = show.cue_of_now("Open", 1.5);
    show.cues.cues.push(cue);
    show.cues.current = Some(0);
    show
}

/// A pose away from the rest pose: arms forward, head turned, fists.
pub fn arms_forward_pose() -> HumanoidPose {
    let mut pose = HumanoidPose::rest(Vec3::new(0.3, 0.95, 2.5));
    let forward_left = Quat::from_rotation_y(-std::f32::consts::FRAC_PI_2);
    let forward_right = Quat::from_rotation_y(std::f32::consts::FRAC_PI_2);
    for (bone, rotation) in [
        (HumanoidBone::LeftUpperArm, forward_left),
        (HumanoidBone::LeftLowerArm, forward_left),
        (HumanoidBone::RightUpperArm, forward_right),
        (HumanoidBone::RightLowerArm, forward_right),
        (HumanoidBone::Head, Quat::from_rotation_y(0.6)),
    ] {
        pose.bone_rotations[bone as usize] = rotation;
    }
    pose.hands = [HandShape::FIST; 2];
    pose
}

fn client_msgs() -> Vec<ClientMsg> {
    let mut msgs: Vec<ClientMsg> = [Role::Stage, Role::Operator, Role::Preview, Role::Camera]
        .into_iter()
        .map(|role| {
            ClientMsg::Hello(ClientHello {
                protocol_version: PROTOCOL_VERSION,
                role,
                name: format!("{} ünïcode", role.name()),
                token: matches!(role, Role::Operator | Role::Camera).then(|| TOKEN.to_owned()),
            })
        })
        .collect();
    msgs.push(ClientMsg::Stats(ClientStats {
        frames_drawn_per_s: 59.5,
        frames_received_per_s: 30.0,
        newest_frame_age_ms: 12.5,
        reconnects: 3,
        backend: Some("WebGPU".to_owned()),
        problems: vec!["Slot 2: robot.glb cannot be shown".to_owned()],
        sensor_to_screen_ms: Some(41.5),
        timing: Some(shared::protocol::StageTiming::Delay),
        output: Some("main".to_owned()),
    }));
    // A camera's picture: a body of 33 landmarks, and nobody.
    let landmarks = (0..shared::camera::BLAZEPOSE_LANDMARKS)
        .map(|i| shared::camera::Landmark {
            image: [0.4 + i as f32 * 0.005, 0.2 + i as f32 * 0.02],
            world_m: [0.01 * i as f32, 0.6 - 0.05 * i as f32, 0.02],
            visibility: 0.9,
        })
        .collect();
    let picture = shared::camera::CameraPose {
        t_micros: 1_234_567,
        aspect: 16.0 / 9.0,
        landmarks,
    };
    msgs.push(ClientMsg::Camera(shared::camera::CameraPose {
        landmarks: Vec::new(),
        ..picture.clone()
    }));
    msgs.push(ClientMsg::Camera(picture));
    msgs.push(ClientMsg::Ping {
        sent_micros: 1_797_000_000_000_000,
    });
    msgs.extend(
        sample_commands()
            .into_iter()
            .enumerate()
            .map(|(id, command)| ClientMsg::Command {
                id: id as u32,
                command,
            }),
    );
    msgs
}

fn server_msgs() -> Vec<ServerMsg> {
    let mut frame = StageFrame::empty(41);
    frame.sensor_time_micros = 1_366_653;
    frame.bridge_time_micros = 1_766_000_000_000_000;
    debug_assert_eq!(frame.slots.len(), SLOT_COUNT);
    vec![
        ServerMsg::Frame(frame),
        ServerMsg::Show(Box::new(show_with_libraries())),
        ServerMsg::Reply {
            id: 7,
            result: Err("there is no slot 9".to_owned()),
            said: Some(shared::said!(
                "bridge-no-slot",
                number = 9_u16,
                count = 6_usize
            )),
        },
        ServerMsg::Refused {
            reason: "wrong version".to_owned(),
        },
    ]
}

fn sample_commands() -> Vec<Command> {
    vec![
        Command::SetModel {
            slot: 0,
            model: Some("a.glb".to_owned()),
        },
        Command::SetVisible {
            slot: 2,
            visible: false,
        },
        Command::SetSkeleton {
            slot: 5,
            skeleton: true,
        },
        Command::SetBlackout(true),
        Command::SetKeepNodeStreams(false),
        Command::FuseAgain {
            take: "a.take".to_owned(),
        },
        Command::Pin {
            slot: 1,
            tracking_id: Some(72_057_594_037_931_101),
        },
        Command::Swap { a: 0, b: 3 },
        Command::SetFilter(FilterSettings::default()),
        Command::SetTrack(Default::default()),
        Command::SetCalibration(Default::default()),
        Command::StartRecording,
        Command::StopRecording,
        Command::SetSource(SourceChoice::Take {
            file: "a.take".to_owned(),
            speed: 2.0,
            looped: true,
        }),
        Command::Transport(Transport::Pause),
        Command::Transport(Transport::Seek { at_s: 1.5 }),
        Command::SetSource(SourceChoice::Demo { seed: 4 }),
        Command::SetSource(SourceChoice::Cameras {
            mount: shared::camera::CameraMount::default(),
            slots: std::array::from_fn(|i| (i == 2).then(|| "left".to_owned())),
        }),
        Command::MeasureCameras(shared::camera::MountMeasure::default()),
        Command::SetVmc(shared::output::VmcSettings {
            enabled: true,
            targets: std::array::from_fn(|i| {
                let host = 20 + u8::try_from(i).unwrap_or(0);
                Some(std::net::SocketAddr::from(([192, 168, 1, host], 39539)))
            }),
            max_rate_hz: 30,
        }),
        Command::SetOscOut(shared::output::OscOutSettings {
            enabled: true,
            target: Some(std::net::SocketAddr::from(([10, 0, 0, 4], 7000))),
            profile: shared::output::OscProfile::Flat,
            max_rate_hz: 30,
        }),
        Command::SetOscIn(shared::control::OscInSettings {
            enabled: true,
            port: 53100,
            allowed_senders: vec![
                std::net::IpAddr::from([192, 168, 1, 30]),
                std::net::IpAddr::from([0u16, 0, 0, 0, 0, 0, 0, 1]),
            ],
        }),
        Command::SetSlotLook {
            slot: 1,
            look: shared::look::SlotLook {
                scale: 0.6,
                offset_m: [0.5, 0.0, -0.2],
                tint: [255, 200, 180],
                label: true,
            },
        },
        Command::SetStageOutput(Box::new(shared::look::StageOutput {
            framing: shared::look::Framing {
                mirror: true,
                aspect: Some(16.0 / 9.0),
                safe_area: 0.9,
                ..shared::look::FramingPreset::Flat.framing()
            },
            ..shared::look::StageOutput::named("side")
        })),
        Command::RemoveStageOutput {
            name: "side".to_owned(),
        },
        Command::StoreCue {
            number: 1,
            cue: Box::new(ShowState::default().cue_of_now("Open", 2.5)),
        },
        Command::Go(shared::cue::CueTarget::Next),
        Command::Go(shared::cue::CueTarget::Name("Open".to_owned())),
        Command::DeleteCue { number: 1 },
    ]
}

fn command_seeds() -> Vec<Vec<u8>> {
    let commands = sample_commands();
    let mut seeds: Vec<Vec<u8>> = commands
        .iter()
        .filter_map(|c| postcard::to_allocvec(c).ok())
        .collect();
    // And all of them in a row.
    seeds.push(seeds.concat());
    seeds
}

/// `frames` frames of the demo from frame `from`, as a take.
fn demo_take(frames: u64, from: u64) -> Vec<u8> {
    let scene = DemoScene::new(7);
    let mut bytes = take::header();
    for index in from..from + frames {
        bytes.extend_from_slice(&take::encode_record(&scene.frame_at(index)));
    }
    bytes
}

fn kinectron_snippet() -> String {
    let joint = r#"{"cameraX":0.1,"cameraY":0.2,"cameraZ":2.0,"orientationX":0,"orientationY":0,"orientationZ":0,"orientationW":1}"#;
    let joints = vec![joint; 25].join(",");
    let element = |id: &str, t: u32| {
        format!(
            r#"{{"bodyIndex":0,"tracked":true,"trackingId":"{id}","leftHandState":3,"rightHandState":2,"joints":[{joints}],"record_timestamp":{t}}}"#
        )
    };
    format!(
        "[{},{},{}]",
        element("1", 0),
        element("2", 0),
        element("1", 33)
    )
}

fn azure_snippet() -> String {
    let positions: Vec<String> = (0..32)
        .map(|i| format!("[{}, {}, 2000.0]", i as f32 * 10.0, -(i as f32) * 20.0))
        .collect();
    let orientations = vec!["[1.0, 0.0, 0.0, 0.0]"; 32].join(", ");
    format!(
        r#"{{
    "k4abt_sdk_version": "1.1.2",
    "frames": [
        {{ "bodies": [ {{ "body_id": 3, "joint_orientations": [{orientations}],
                          "joint_positions": [{}] }} ],
           "frame_id": 0, "num_bodies": 1, "timestamp_usec": 1000 }},
        {{ "bodies": [], "frame_id": 2, "num_bodies": 0, "timestamp_usec": 67667 }}
    ]
}}"#,
        positions.join(", ")
    )
}

fn ntu_snippet() -> String {
    let joint = "0.1 0.2 3.1 250.5 200.1 960.2 540.3 1 0 0 0 2\n";
    let body = |id: u64| format!("{id} 0 1 1 1 1 0 0.01 0.02 2\n25\n{}", joint.repeat(25));
    format!(
        "2\n1\n{}2\n{}{}",
        body(72_057_594_037_931_101),
        body(7),
        body(8)
    )
}

fn csv_snippet() -> String {
    let joint = "0.1,0.2,2.5,2,";
    let line = |t: u64| format!("{t},{}", joint.repeat(25));
    format!("{}\n{}\n", line(1_000_000), line(1_333_333))
}

/// The same model as a `.gltf`: JSON with its buffer as a `data:` URI (the other form the
/// loader takes, and one a fuzzer can mutate field by field).
fn gltf_with_embedded_buffer(glb: &[u8]) -> Option<Vec<u8>> {
    use base64::Engine as _;
    let u32_at = |at: usize| -> Option<usize> {
        let bytes: [u8; 4] = glb.get(at..at + 4)?.try_into().ok()?;
        Some(u32::from_le_bytes(bytes) as usize)
    };
    let json_len = u32_at(12)?;
    let json = glb.get(20..20 + json_len)?;
    let bin_at = 20 + json_len;
    let bin_len = u32_at(bin_at)?;
    let bin = glb.get(bin_at + 8..bin_at + 8 + bin_len)?;
    let mut document: serde_json::Value = serde_json::from_slice(json).ok()?;
    let uri = format!(
        "data:application/octet-stream;base64,{}",
        base64::engine::general_purpose::STANDARD.encode(bin)
    );
    document.get_mut("buffers")?.get_mut(0)?["uri"] = serde_json::Value::String(uri);
    serde_json::to_vec(&document).ok()
}
