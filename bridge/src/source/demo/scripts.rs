//! The demo's scripts: who walks where, and does what, during one loop.

use super::{Action, Performer, key};

/// The calm demo: six performers of different heights side by side, 0.62 m apart at one
/// depth (so none hides another from the sensor), each keeping to their spot for the whole
/// loop: a small sway, a wave and a turn now and then, at times that differ between them.
pub(super) fn calm() -> Vec<Performer> {
    use Action::*;
    let heights_m = [1.80, 1.65, 1.72, 1.58, 1.92, 1.69];
    heights_m
        .iter()
        .enumerate()
        .map(|(i, &height_m)| {
            let x = -1.55 + 0.62 * i as f32;
            let offset_s = 7.0 * i as f32;
            Performer {
                height_m,
                path: vec![
                    key(0.0, x, -3.0),
                    key(15.0, x + 0.08, -3.05),
                    key(30.0, x, -2.95),
                    key(45.0, x - 0.08, -3.0),
                    key(60.0, x, -3.0),
                ],
                actions: vec![
                    (2.0 + offset_s, 6.0 + offset_s, Wave),
                    (46.0 - offset_s * 0.5, 50.0 - offset_s * 0.5, TurnBack),
                ],
            }
        })
        .collect()
}

/// The show demo: six performers of different heights entering and leaving from the wings,
/// passing behind each other, turning their backs, waving and crouching.
pub(super) fn show() -> Vec<Performer> {
    use Action::*;
    vec![
        Performer {
            height_m: 1.80,
            path: vec![
                key(0.0, 3.6, -2.2),
                key(4.0, 0.9, -2.2),
                key(10.0, 0.9, -2.2),
                key(14.0, -0.6, -2.4),
                key(24.0, -0.6, -2.4),
                key(30.0, -3.6, -2.4),
                key(36.0, -3.6, -2.4),
                key(40.0, -1.2, -2.6),
                key(50.0, -1.2, -2.6),
                key(55.0, 1.2, -2.3),
                key(60.0, 3.6, -2.2),
            ],
            actions: vec![
                (4.5, 9.5, Wave),
                (14.5, 18.5, TurnBack),
                (19.5, 23.5, Crouch),
            ],
        },
        Performer {
            height_m: 1.65,
            path: vec![
                key(0.0, -3.6, -3.6),
                key(2.0, -3.6, -3.6),
                key(12.0, 3.6, -3.6),
                key(20.0, 3.6, -3.0),
                key(26.0, 0.0, -3.0),
                key(36.0, 0.0, -3.0),
                key(42.0, -3.6, -3.4),
                key(60.0, -3.6, -3.6),
            ],
            actions: vec![(27.0, 32.0, Wave), (32.5, 35.5, TurnBack)],
        },
        Performer {
            height_m: 1.72,
            path: vec![
                key(0.0, 1.1, -2.0),
                key(5.0, 1.1, -2.0),
                key(11.0, -1.0, -2.0),
                key(24.0, -1.0, -2.0),
                key(30.0, 1.0, -1.6),
                key(40.0, 1.0, -1.6),
                key(44.0, 1.1, -2.0),
                key(60.0, 1.1, -2.0),
            ],
            actions: vec![
                (16.0, 20.0, TurnBack),
                (32.0, 36.0, Crouch),
                (48.0, 53.0, Wave),
            ],
        },
        Performer {
            height_m: 1.58,
            path: vec![
                key(0.0, -3.6, -4.0),
                key(15.0, -3.6, -4.0),
                key(20.0, -1.8, -4.0),
                key(25.0, -1.8, -4.0),
                key(33.0, 2.0, -4.0),
                key(36.0, 3.6, -4.0),
                key(40.0, 3.6, -5.5),
                key(56.0, -3.6, -5.5),
                key(60.0, -3.6, -4.0),
            ],
            actions: vec![(20.5, 24.5, Wave)],
        },
        Performer {
            height_m: 1.92,
            path: vec![
                key(0.0, 0.3, -4.9),
                key(8.0, 0.3, -4.9),
                key(12.0, 0.3, -3.3),
                key(20.0, 0.3, -3.3),
                key(24.0, -1.2, -3.0),
                key(32.0, -1.2, -3.0),
                key(40.0, 0.3, -4.9),
                key(60.0, 0.3, -4.9),
            ],
            actions: vec![(13.0, 17.0, TurnBack), (26.0, 30.0, Crouch)],
        },
        Performer {
            height_m: 1.70,
            path: vec![
                key(0.0, 3.6, -2.8),
                key(40.0, 3.6, -2.8),
                key(45.0, 1.5, -2.8),
                key(50.0, 1.5, -2.8),
                key(54.0, -1.8, -3.2),
                key(56.0, -3.6, -3.0),
                key(57.0, -3.6, -5.5),
                key(59.5, 3.6, -5.5),
                key(60.0, 3.6, -2.8),
            ],
            actions: vec![(45.5, 49.5, Wave)],
        },
    ]
}

/// The crossings: six performers within 5 cm of each other's height, so that proportions alone
/// barely tell them apart. They cross in pairs (0 and 1 at 8 s) and threes (2, 3 and 5 behind 4
/// at 14 s); walk behind someone for two to three seconds (3 behind 1 from 21 s, 5 behind 2 from
/// 21 s); leave at one side and come back at the other (4 and 1 from 27 s, and everyone across
/// the loop's seam, as actors do crossing behind the set); and two of them (2 and 3) swap places
/// while both are hidden behind a pair standing downstage (0 and 4, from 40 s).
pub(super) fn crossings() -> Vec<Performer> {
    use Action::*;
    vec![
        Performer {
            height_m: 1.70,
            path: vec![
                key(0.0, -3.6, -2.2),
                key(3.0, -1.5, -2.2),
                key(6.0, -1.5, -2.2),
                key(10.0, 1.7, -3.0),
                key(36.0, 1.7, -3.0),
                key(38.0, 0.1, -1.6),
                key(46.0, 0.1, -1.6),
                key(50.0, 3.6, -2.2),
            ],
            actions: vec![(12.0, 16.0, Wave), (22.0, 26.0, TurnBack)],
        },
        Performer {
            height_m: 1.74,
            path: vec![
                key(0.0, 3.6, -2.2),
                key(3.0, 1.5, -2.2),
                key(6.0, 1.5, -2.2),
                key(10.0, -1.1, -2.0),
                key(16.0, -1.1, -2.0),
                key(17.0, -0.6, -1.9),
                key(27.0, -0.6, -1.9),
                key(30.5, -3.0, -4.6),
                key(31.0, -3.0, -5.2),
                key(35.0, 3.0, -5.2),
                key(36.0, 3.0, -4.2),
                key(38.5, 1.9, -3.2),
                key(50.0, 1.9, -3.2),
                key(53.0, 3.6, -3.2),
            ],
            actions: vec![(40.0, 44.0, Wave)],
        },
        Performer {
            height_m: 1.72,
            path: vec![
                key(0.5, 3.6, -3.4),
                key(4.0, -1.0, -3.4),
                key(12.0, -1.0, -3.4),
                key(16.0, 1.2, -3.0),
                key(38.0, 1.2, -3.0),
                key(45.0, -1.2, -3.0),
                key(50.0, -1.2, -3.0),
                key(54.0, -3.6, -3.0),
            ],
            actions: vec![(28.0, 32.0, Crouch)],
        },
        Performer {
            height_m: 1.73,
            path: vec![
                key(0.5, -3.6, -3.4),
                key(4.0, 1.0, -3.4),
                key(12.0, 1.0, -3.4),
                key(16.5, -2.4, -3.8),
                key(17.0, -2.4, -3.8),
                key(25.8, -0.2, -3.8),
                key(28.0, -0.2, -3.8),
                key(37.0, -1.2, -3.6),
                key(38.0, -1.2, -3.6),
                key(45.0, 1.2, -3.6),
                key(51.0, 1.2, -3.6),
                key(55.0, 3.6, -3.6),
            ],
            actions: vec![(30.0, 34.0, TurnBack)],
        },
        Performer {
            height_m: 1.71,
            path: vec![
                key(1.0, -3.6, -1.6),
                key(4.0, 0.0, -1.6),
                key(26.0, 0.0, -1.6),
                key(29.5, 3.0, -4.6),
                key(30.0, 3.0, -5.2),
                key(34.0, -3.0, -5.2),
                key(35.0, -3.0, -4.0),
                key(37.5, -0.1, -1.6),
                key(47.0, -0.1, -1.6),
                key(51.0, 3.6, -1.6),
            ],
            actions: vec![(8.0, 12.0, Crouch), (18.0, 22.0, Wave)],
        },
        Performer {
            height_m: 1.75,
            path: vec![
                key(1.0, -3.6, -4.2),
                key(5.0, -1.8, -4.2),
                key(12.0, -1.8, -4.2),
                key(16.0, 1.2, -4.2),
                key(19.0, 1.2, -4.2),
                key(24.3, 2.0, -4.2),
                key(48.0, 2.0, -4.2),
                key(50.0, 3.6, -4.4),
            ],
            actions: vec![(34.0, 38.0, Wave)],
        },
    ]
}
