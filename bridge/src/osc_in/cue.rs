//! What an OSC cue asks: one message read into the dashboard's own [`Command`], which the show
//! then checks and applies exactly as it does the dashboard's. Pure.
//!
//! Addresses (slots counted from 1, as on the stage; a flag is `1`/`0` as an int, a float, an
//! OSC bool or the strings `true`/`false`/`on`/`off`, and no argument means on):
//!
//! | address | arguments | does |
//! |---|---|---|
//! | `/kehastus/slot/N/model` | name (none or `""`: the mannequin) | the slot's model |
//! | `/kehastus/slot/N/visible` | flag | show or hide the avatar |
//! | `/kehastus/slot/N/show`, `/kehastus/slot/N/hide` | — | the same |
//! | `/kehastus/slot/N/skeleton` | flag | the skeleton view |
//! | `/kehastus/swap` | slot, slot | exchange two slots' performers |
//! | `/kehastus/blackout` | flag | every avatar out (with a 1 s fade), or back |
//! | `/kehastus/record/start`, `/kehastus/record/stop` | — | a take |
//! | `/kehastus/source/demo` | seed (1) | the demo performers |
//! | `/kehastus/source/take` | file, speed (1), loop flag (off) | replay a take |
//! | `/kehastus/source/kinect2` | — | a Kinect v2 |
//! | `/kehastus/source/azure-kinect` | processing (`gpu`), device (0) | an Azure Kinect / Femto |
//! | `/kehastus/play`, `/kehastus/pause` | — | the replay |
//! | `/kehastus/seek` | seconds | the replay |
//! | `/kehastus/go`, `/kehastus/cue/go` | cue number or name (none: the next cue) | GO |
//! | `/kehastus/cue/next`, `/kehastus/cue/previous` | — | GO on the next or previous cue |

use rosc::{OscMessage, OscType};
use shared::SLOT_COUNT;
use shared::cue::CueTarget;
use shared::show::{Command, CommandError};
use shared::source::{ProcessingMode, SourceChoice, Transport};

/// Every cue address starts with this.
pub const PREFIX: &str = "/kehastus";

/// A flag: 1/0 in any numeric type, an OSC bool, or a word.
fn flag(arg: &OscType) -> Option<bool> {
    match arg {
        OscType::Bool(b) => Some(*b),
        OscType::Int(i) if *i == 0 || *i == 1 => Some(*i == 1),
        OscType::Long(i) if *i == 0 || *i == 1 => Some(*i == 1),
        OscType::Float(f) if *f == 0.0 || *f == 1.0 => Some(*f == 1.0),
        OscType::Double(f) if *f == 0.0 || *f == 1.0 => Some(*f == 1.0),
        OscType::String(s) => match s.to_ascii_lowercase().as_str() {
            "1" | "true" | "on" => Some(true),
            "0" | "false" | "off" => Some(false),
            _ => None,
        },
        _ => None,
    }
}

/// A whole number from an int, a long, an integral float or a numeric string.
fn whole(arg: &OscType) -> Option<i64> {
    match arg {
        OscType::Int(i) => Some(i64::from(*i)),
        OscType::Long(i) => Some(*i),
        OscType::Float(f) if f.fract() == 0.0 && f.is_finite() => Some(*f as i64),
        OscType::Double(f) if f.fract() == 0.0 && f.is_finite() => Some(*f as i64),
        OscType::String(s) => s.trim().parse().ok(),
        _ => None,
    }
}

/// A number from any numeric type or a numeric string.
fn number(arg: &OscType) -> Option<f32> {
    match arg {
        OscType::Int(i) => Some(*i as f32),
        OscType::Long(i) => Some(*i as f32),
        OscType::Float(f) => Some(*f),
        OscType::Double(f) => Some(*f as f32),
        OscType::String(s) => s.trim().parse().ok(),
        _ => None,
    }
}

/// A slot as people count them (1 to 6) into the command's index.
fn slot(number: i64) -> Result<u8, String> {
    match u8::try_from(number) {
        Ok(n @ 1..) if usize::from(n) <= SLOT_COUNT => Ok(n - 1),
        _ => Err(CommandError::UnknownSlot {
            number: u16::try_from(number.clamp(0, i64::from(u16::MAX))).unwrap_or(u16::MAX),
        }
        .to_string()),
    }
}

/// The message's arguments, checked for count, with the address for sentences.
struct Args<'a> {
    address: &'a str,
    args: &'a [OscType],
}

impl<'a> Args<'a> {
    fn at_most(&self, count: usize) -> Result<(), String> {
        if self.args.len() > count {
            return Err(format!(
                "{} takes at most {count} argument{}, not {}",
                self.address,
                if count == 1 { "" } else { "s" },
                self.args.len()
            ));
        }
        Ok(())
    }

    fn flag(&self, i: usize, absent: bool) -> Result<bool, String> {
        match self.args.get(i) {
            None => Ok(absent),
            Some(arg) => {
                flag(arg).ok_or_else(|| format!("{} takes 1 or 0, not {arg:?}", self.address))
            }
        }
    }

    fn whole(&self, i: usize, what: &str) -> Result<Option<i64>, String> {
        self.args
            .get(i)
            .map(|arg| {
                whole(arg).ok_or_else(|| {
                    format!("{}: {what} {arg:?} is not a whole number", self.address)
                })
            })
            .transpose()
    }

    fn number(&self, i: usize, what: &str) -> Result<Option<f32>, String> {
        self.args
            .get(i)
            .map(|arg| {
                number(arg)
                    .ok_or_else(|| format!("{}: {what} {arg:?} is not a number", self.address))
            })
            .transpose()
    }

    fn text(&self, i: usize, what: &str) -> Result<Option<&'a str>, String> {
        match self.args.get(i) {
            None => Ok(None),
            Some(OscType::String(s)) => Ok(Some(s.as_str())),
            Some(arg) => Err(format!(
                "{}: {what} must be a string, not {arg:?}",
                self.address
            )),
        }
    }
}

/// The command a cue asks for, or why it asks for none (a sentence for the sender).
pub fn command(message: &OscMessage) -> Result<Command, String> {
    let address = message.addr.as_str();
    let unknown = || {
        format!(
            "{address} is not a Kehastus cue: they start with {PREFIX}/ (slot/N/model, \
             slot/N/visible, record/start, source/take, play… see docs/PROTOCOL.md)"
        )
    };
    let rest = address.strip_prefix(PREFIX).ok_or_else(unknown)?;
    let parts: Vec<&str> = rest.split('/').skip(1).collect();
    let args = Args {
        address,
        args: &message.args,
    };
    let command = match parts.as_slice() {
        ["slot", n, what] => {
            let slot = slot(
                n.parse()
                    .map_err(|_| format!("{address}: {n:?} is not a slot number"))?,
            )?;
            match *what {
                "model" => {
                    args.at_most(1)?;
                    let model = args
                        .text(0, "the model")?
                        .filter(|name| !name.is_empty())
                        .map(str::to_owned);
                    Command::SetModel { slot, model }
                }
                "visible" | "show" | "hide" => {
                    args.at_most(usize::from(*what == "visible"))?;
                    let visible = *what == "show" || (*what == "visible" && args.flag(0, true)?);
                    Command::SetVisible { slot, visible }
                }
                "skeleton" => {
                    args.at_most(1)?;
                    Command::SetSkeleton {
                        slot,
                        skeleton: args.flag(0, true)?,
                    }
                }
                _ => return Err(unknown()),
            }
        }
        ["swap"] => {
            args.at_most(2)?;
            let (Some(a), Some(b)) = (args.whole(0, "slot")?, args.whole(1, "slot")?) else {
                return Err(format!("{address} takes two slots, from 1 to {SLOT_COUNT}"));
            };
            Command::Swap {
                a: slot(a)?,
                b: slot(b)?,
            }
        }
        ["blackout"] => {
            args.at_most(1)?;
            Command::SetBlackout(args.flag(0, true)?)
        }
        ["record", "start"] => {
            args.at_most(0)?;
            Command::StartRecording
        }
        ["record", "stop"] => {
            args.at_most(0)?;
            Command::StopRecording
        }
        ["source", "demo"] => {
            args.at_most(1)?;
            let seed = args.whole(0, "the seed")?.unwrap_or(1);
            let seed =
                u64::try_from(seed).map_err(|_| format!("{address}: seed {seed} is negative"))?;
            Command::SetSource(SourceChoice::Demo { seed })
        }
        ["source", "take"] => {
            args.at_most(3)?;
            let Some(file) = args.text(0, "the take")? else {
                return Err(format!("{address} takes the take's file name"));
            };
            Command::SetSource(SourceChoice::Take {
                file: file.to_owned(),
                speed: args.number(1, "the speed")?.unwrap_or(1.0),
                looped: args.flag(2, false)?,
            })
        }
        ["source", "kinect2"] => {
            args.at_most(0)?;
            Command::SetSource(SourceChoice::Kinect2)
        }
        ["source", "azure-kinect"] => {
            args.at_most(2)?;
            let processing = match args.text(0, "the processing")? {
                None => ProcessingMode::Gpu,
                Some(text) => ProcessingMode::ALL
                    .into_iter()
                    .find(|mode| mode.label().eq_ignore_ascii_case(text))
                    .ok_or_else(|| {
                        let names: Vec<&str> =
                            ProcessingMode::ALL.iter().map(|m| m.label()).collect();
                        format!("{address}: {text:?} is not one of {}", names.join(", "))
                    })?,
            };
            let device = args.whole(1, "the device")?.unwrap_or(0);
            let device = u32::try_from(device)
                .map_err(|_| format!("{address}: there is no sensor #{device}"))?;
            Command::SetSource(SourceChoice::AzureKinect { processing, device })
        }
        ["play"] => {
            args.at_most(0)?;
            Command::Transport(Transport::Play)
        }
        ["pause"] => {
            args.at_most(0)?;
            Command::Transport(Transport::Pause)
        }
        ["seek"] => {
            args.at_most(1)?;
            let Some(at_s) = args.number(0, "the time")? else {
                return Err(format!(
                    "{address} takes the time in seconds from the start"
                ));
            };
            Command::Transport(Transport::Seek { at_s })
        }
        ["go"] | ["cue", "go"] => {
            args.at_most(1)?;
            let target = match args.args.first() {
                None => CueTarget::Next,
                // A number in any OSC type is the cue's number; other text is its name.
                Some(OscType::String(text)) if text.trim().parse::<i64>().is_err() => {
                    CueTarget::Name(text.clone())
                }
                Some(_) => {
                    let number = args.whole(0, "the cue")?.unwrap_or(0);
                    CueTarget::Number(
                        u16::try_from(number)
                            .map_err(|_| format!("{address}: there is no cue {number}"))?,
                    )
                }
            };
            Command::Go(target)
        }
        ["cue", "next"] => {
            args.at_most(0)?;
            Command::Go(CueTarget::Next)
        }
        ["cue", "previous"] => {
            args.at_most(0)?;
            Command::Go(CueTarget::Previous)
        }
        _ => return Err(unknown()),
    };
    Ok(command)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cue(address: &str, args: Vec<OscType>) -> Result<Command, String> {
        command(&OscMessage {
            addr: address.to_owned(),
            args,
        })
    }

    #[test]
    fn every_cue_becomes_the_dashboards_command() {
        use OscType::{Bool, Float, Int, String as S};
        let cases = [
            (
                cue("/kehastus/blackout", vec![]),
                Command::SetBlackout(true),
            ),
            (
                cue("/kehastus/blackout", vec![Int(0)]),
                Command::SetBlackout(false),
            ),
            (
                cue("/kehastus/slot/2/model", vec![S("robot.vrm".into())]),
                Command::SetModel {
                    slot: 1,
                    model: Some("robot.vrm".into()),
                },
            ),
            (
                cue("/kehastus/slot/6/model", vec![]),
                Command::SetModel {
                    slot: 5,
                    model: None,
                },
            ),
            (
                cue("/kehastus/slot/1/visible", vec![Int(0)]),
                Command::SetVisible {
                    slot: 0,
                    visible: false,
                },
            ),
            (
                cue("/kehastus/slot/1/visible", vec![Float(1.0)]),
                Command::SetVisible {
                    slot: 0,
                    visible: true,
                },
            ),
            (
                cue("/kehastus/slot/3/hide", vec![]),
                Command::SetVisible {
                    slot: 2,
                    visible: false,
                },
            ),
            (
                cue("/kehastus/slot/3/skeleton", vec![Bool(true)]),
                Command::SetSkeleton {
                    slot: 2,
                    skeleton: true,
                },
            ),
            (
                cue("/kehastus/swap", vec![Int(1), S("4".into())]),
                Command::Swap { a: 0, b: 3 },
            ),
            (
                cue("/kehastus/record/start", vec![]),
                Command::StartRecording,
            ),
            (cue("/kehastus/record/stop", vec![]), Command::StopRecording),
            (cue("/kehastus/go", vec![]), Command::Go(CueTarget::Next)),
            (
                cue("/kehastus/cue/go", vec![Int(3)]),
                Command::Go(CueTarget::Number(3)),
            ),
            (
                cue("/kehastus/go", vec![S(" 4".into())]),
                Command::Go(CueTarget::Number(4)),
            ),
            (
                cue("/kehastus/cue/go", vec![S("Forest".into())]),
                Command::Go(CueTarget::Name("Forest".into())),
            ),
            (
                cue("/kehastus/cue/previous", vec![]),
                Command::Go(CueTarget::Previous),
            ),
            (
                cue("/kehastus/cue/next", vec![]),
                Command::Go(CueTarget::Next),
            ),
            (
                cue("/kehastus/source/demo", vec![]),
                Command::SetSource(SourceChoice::Demo { seed: 1 }),
            ),
            (
                cue(
                    "/kehastus/source/take",
                    vec![S("act1.take".into()), Float(0.5), S("on".into())],
                ),
                Command::SetSource(SourceChoice::Take {
                    file: "act1.take".into(),
                    speed: 0.5,
                    looped: true,
                }),
            ),
            (
                cue(
                    "/kehastus/source/azure-kinect",
                    vec![S("CPU".into()), Int(1)],
                ),
                Command::SetSource(SourceChoice::AzureKinect {
                    processing: ProcessingMode::Cpu,
                    device: 1,
                }),
            ),
            (
                cue("/kehastus/pause", vec![]),
                Command::Transport(Transport::Pause),
            ),
            (
                cue("/kehastus/seek", vec![Int(12)]),
                Command::Transport(Transport::Seek { at_s: 12.0 }),
            ),
        ];
        for (got, want) in cases {
            assert_eq!(got, Ok(want));
        }
    }

    #[test]
    fn a_bad_cue_is_refused_with_a_sentence() {
        use OscType::{Int, String as S};
        for (address, args, says) in [
            ("/cue/1/start", vec![], "not a Kehastus cue"),
            (
                "/kehastus/slot/7/visible",
                vec![],
                "there is no slot 7: slots are 1 to 6",
            ),
            ("/kehastus/slot/0/visible", vec![], "there is no slot 0"),
            ("/kehastus/slot/x/visible", vec![], "not a slot number"),
            ("/kehastus/slot/1/visible", vec![Int(2)], "takes 1 or 0"),
            (
                "/kehastus/slot/1/visible",
                vec![Int(1), Int(1)],
                "at most 1 argument",
            ),
            ("/kehastus/slot/1/model", vec![Int(3)], "must be a string"),
            ("/kehastus/swap", vec![Int(1)], "two slots"),
            ("/kehastus/source/take", vec![], "file name"),
            (
                "/kehastus/source/azure-kinect",
                vec![S("tpu".into())],
                "not one of",
            ),
            ("/kehastus/seek", vec![S("soon".into())], "not a number"),
            ("/kehastus/go", vec![Int(-2)], "no cue -2"),
            (
                "/kehastus/go",
                vec![OscType::Float(1.5)],
                "not a whole number",
            ),
            ("/kehastus/cue/next", vec![Int(1)], "at most 0"),
            ("/kehastus/record/begin", vec![], "not a Kehastus cue"),
        ] {
            let error = cue(address, args).unwrap_err();
            assert!(error.contains(says), "{address}: {error}");
        }
    }
}
