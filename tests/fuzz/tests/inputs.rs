//! The fuzz targets' inputs in the ordinary test run: every seed is still accepted by its reader
//! (and is written out for `cargo xtask fuzz` when `KEHASTUS_FUZZ_SEEDS` names a folder), every
//! property holds on the seeds and on cheap deterministic mutations of them, and every input in
//! `regressions/` — each one something a fuzzer once broke — passes.

use std::path::{Path, PathBuf};

use fuzz::{TARGETS, seeds, target};

#[test]
fn every_seed_is_accepted_by_its_reader() {
    let out = std::env::var_os("KEHASTUS_FUZZ_SEEDS").map(PathBuf::from);
    for target in &TARGETS {
        let seeds = seeds::for_target(target.name);
        assert!(
            seeds.len() >= 2,
            "{} has {} seeds",
            target.name,
            seeds.len()
        );
        for (i, seed) in seeds.iter().enumerate() {
            assert!(
                (target.accepts)(seed),
                "seed {i} of {} is no longer accepted: the format changed under it",
                target.name
            );
        }
        if let Some(out) = &out {
            let dir = out.join(target.name);
            std::fs::create_dir_all(&dir).unwrap();
            for (i, seed) in seeds.iter().enumerate() {
                std::fs::write(dir.join(format!("seed-{i}")), seed).unwrap();
            }
        }
    }
}

/// Truncations and byte changes at evenly spaced places: a few hundred inputs per seed, the same
/// every run.
fn near(seed: &[u8]) -> impl Iterator<Item = Vec<u8>> + '_ {
    let places = |count: usize| {
        let len = seed.len().max(1);
        (0..count)
            .map(move |i| i * len / count)
            .filter(|&at| at < seed.len())
    };
    let cuts = places(48).map(|at| seed[..at].to_vec());
    let changes = places(48).flat_map(move |at| {
        [0x00, 0xff, seed[at].wrapping_add(1), seed[at] ^ 0x80].map(|byte| {
            let mut changed = seed.to_vec();
            changed[at] = byte;
            changed
        })
    });
    std::iter::once(seed.to_vec()).chain(cuts).chain(changes)
}

#[test]
fn the_properties_hold_near_every_seed() {
    for target in &TARGETS {
        let mut inputs = 0;
        for seed in seeds::for_target(target.name) {
            for input in near(&seed) {
                (target.run)(&input);
                inputs += 1;
            }
        }
        eprintln!("{}: {inputs} inputs", target.name);
    }
}

#[test]
fn every_regression_input_passes() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("regressions");
    let mut inputs = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if !path.is_dir() {
            continue; // The README.
        }
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        let target = target(&name)
            .unwrap_or_else(|| panic!("regressions/{name} is not named after a fuzz target"));
        for input in std::fs::read_dir(&path).unwrap() {
            let input = input.unwrap().path();
            eprintln!("{name}: {}", input.display());
            (target.run)(&std::fs::read(&input).unwrap());
            inputs += 1;
        }
    }
    eprintln!("{inputs} regression inputs pass");
}
