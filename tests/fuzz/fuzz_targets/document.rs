//! Fuzz target for the editor: a small character (one of a few fixture files, read through
//! the window's load path, or a template) is edited by a sequence of session commands decoded
//! from the input (keys, key moves and deletes, tweaks, key drags, falloff, renames, skeleton
//! edits, frame count and time, pins, foot contacts and their clean-up, groups, undo, redo,
//! saves). Checks: nothing panics; every
//! saved file reads back to the clip that was baked, and saving that file again unedited gives
//! the same bytes; after undoing everything, saving gives the original bytes back exactly, and
//! redoing as often gives the edited bytes back.
#![no_main]

use std::path::{Path, PathBuf};

use bvh_studio::bvh::{FrameOrigin, read_bvh, write_bvh};
use bvh_studio::motion::{Channel, ChannelLayout, JointId, RotationOrder, Sampling, Skeleton};
use bvh_studio::edit::cleanup::CleanupSettings;
use bvh_studio::edit::{ChannelChoice, EditCommand, Falloff, Interpolation, Pin, Template, Timing};
use bvh_studio::motion::contacts::ContactSettings;
use bvh_studio::edit::filters::{ButterworthOrder, FilterSettings, Smoothing};
use bvh_studio::edit::simplify::SimplifyTolerance;
use bvh_studio::scene::trails::{GhostSettings, GhostSpan, TrailJoints, TrailSettings, MAX_GHOSTS, MAX_TRAIL_POINTS};
use bvh_studio::session::compare::{CompareChoice, CompareWith};
use bvh_studio::session::{CharactersCommand, Command, ContactId, CurvesCommand, DisplayCommand, EditingCommand, FeetCommand, FixSliding, PlaybackCommand, SelectionCommand, Session};
use bvh_studio::viewer::loading::character_from_bytes;
use glam::Vec3;
use libfuzzer_sys::fuzz_target;

/// Width over height of the view drawn.
const ASPECT: f32 = 16.0 / 9.0;
/// Most commands decoded from one input, so that one input runs in milliseconds.
const MAX_COMMANDS: usize = 64;
/// Most frames a decoded frame count asks for (besides a few far too many, refused).
const MAX_FRAMES: usize = 48;
/// Most commands in one decoded batch.
const MAX_BATCH: usize = 4;

/// A fixture file's name and bytes.
macro_rules! fixture {
    ($name:literal) => {
        ($name, include_bytes!(concat!("../../data/", $name)))
    };
}

/// Small files the editing starts from, read as the window reads them.
const FILES: [(&str, &[u8]); 12] = [
    fixture!("channel_orders.bvh"),
    fixture!("z_up_figure.bvh"),
    fixture!("two_roots.bvh"),
    fixture!("names_with_spaces.bvh"),
    fixture!("nonroot_positions.bvh"),
    fixture!("wrapped_frames.bvh"),
    fixture!("line_endings_cr.bvh"),
    fixture!("bom.bvh"),
    fixture!("number_forms.bvh"),
    fixture!("no_final_newline.bvh"),
    fixture!("zero_frames.bvh"),
    fixture!("leaf_without_end_site.bvh"),
];

/// Names tried for renames and new joints: valid, duplicate-prone and unwritable ones.
const NAMES: [&str; 14] = [
    "Hips", "Spine", "Chest", "LeftArm", "RightArm", "LeftLeg", "Tail", "Joint 2", "", " x", "x}",
    "a\nb", "{", "End",
];

/// Reads the fuzz input from the front; past its end every byte reads as zero.
struct Input<'a> {
    bytes: &'a [u8],
}

impl Input<'_> {
    fn is_empty(&self) -> bool {
        self.bytes.is_empty()
    }

    fn byte(&mut self) -> u8 {
        match self.bytes.split_first() {
            Some((&first, rest)) => {
                self.bytes = rest;
                first
            }
            None => 0,
        }
    }

    /// A number below `count` (zero when `count` is zero).
    fn below(&mut self, count: usize) -> usize {
        let wide = usize::from(self.byte()) | (usize::from(self.byte()) << 8);
        wide.checked_rem(count).unwrap_or(0)
    }

    fn flag(&mut self) -> bool {
        self.byte() & 1 == 1
    }

    /// A channel value: usually a modest number, sometimes one the document must refuse.
    fn value(&mut self) -> f32 {
        match self.byte() {
            0 => f32::NAN,
            1 => f32::INFINITY,
            2 => f32::NEG_INFINITY,
            3 => -0.0,
            4 => 1.0e30,
            5 => -1.0e-30,
            6 => f32::MAX,
            _ => f32::from(i16::from_le_bytes([self.byte(), self.byte()])) / 16.0,
        }
    }

    fn offset(&mut self) -> Vec3 {
        Vec3::new(self.value(), self.value(), self.value())
    }

    fn interpolation(&mut self) -> Interpolation {
        Interpolation::ALL[self.below(Interpolation::ALL.len())]
    }

    fn layout(&mut self) -> ChannelLayout {
        ChannelLayout {
            positions: self.flag(),
            rotation_order: RotationOrder::ALL[self.below(RotationOrder::ALL.len())],
        }
    }

    fn name(&mut self, session: &Session) -> String {
        let document = &session.characters()[0].document;
        match self.byte() % 4 {
            // A name already there.
            0 => {
                let joint = JointId(self.below(document.skeleton().joints().len()) as u32);
                document.joint_name(joint).unwrap_or("End").to_owned()
            }
            1 => document.free_joint_name("Joint"),
            _ => NAMES[self.below(NAMES.len())].to_owned(),
        }
    }

    fn frame_count(&mut self) -> usize {
        match self.byte() {
            0 => usize::MAX,
            1 => 1 << 40,
            2 => bvh_studio::edit::MAX_MOTION_VALUES + 1,
            _ => self.below(MAX_FRAMES + 1),
        }
    }

    fn frame_time_secs(&mut self) -> f64 {
        const TIMES: [f64; 10] = [
            1.0 / 30.0,
            0.01,
            0.5,
            0.0,
            -1.0,
            f64::NAN,
            f64::INFINITY,
            1.0e-300,
            1.0e300,
            0.1 + 0.2,
        ];
        TIMES[self.below(TIMES.len())]
    }
}

/// Joints, channels and frames of the character now, with some beyond, to be refused.
struct Extent {
    joints: usize,
    channels: usize,
    frames: usize,
}

impl Extent {
    fn of(session: &Session) -> Extent {
        let document = &session.characters()[0].document;
        Extent {
            joints: document.skeleton().joints().len() + 2,
            channels: document.channel_count() + 2,
            frames: document.frame_count() + 2,
        }
    }
}

/// One document command decoded from the input (`depth` limits batches within batches).
fn edit_command(input: &mut Input<'_>, session: &Session, depth: usize) -> EditCommand {
    let extent = Extent::of(session);
    let joint = |input: &mut Input<'_>| JointId(input.below(extent.joints) as u32);
    match input.byte() % 18 {
        0 | 1 => EditCommand::SetKey {
            channel: input.below(extent.channels),
            frame: input.below(extent.frames),
            value: input.value(),
            interpolation: input.interpolation(),
        },
        2 => EditCommand::MoveKey {
            channel: input.below(extent.channels),
            from_frame: input.below(extent.frames),
            to_frame: input.below(extent.frames),
        },
        3 => EditCommand::DeleteKey {
            channel: input.below(extent.channels),
            frame: input.below(extent.frames),
        },
        4 => EditCommand::SetKeyInterpolation {
            channel: input.below(extent.channels),
            frame: input.below(extent.frames),
            interpolation: input.interpolation(),
        },
        5 => EditCommand::SetFalloff(match input.byte() % 10 {
            8 => Falloff::Hold,
            // Tenths of a second up to 25.5 s (past the clip), now and then a refused time.
            9 => Falloff::Seconds(f64::from(input.byte()) / 10.0 - 0.5),
            frames => Falloff::Frames(usize::from(frames)),
        }),
        6 => EditCommand::RenameJoint {
            joint: joint(input),
            name: input.name(session),
        },
        7 => EditCommand::AddJoint {
            parent: joint(input),
            name: input.name(session),
            offset: input.offset(),
            channels: input.layout(),
        },
        8 => EditCommand::InsertJoint {
            above: joint(input),
            name: input.name(session),
        },
        9 => EditCommand::DeleteJoint {
            joint: joint(input),
        },
        10 => EditCommand::SetOffset {
            joint: joint(input),
            offset: input.offset(),
        },
        11 => EditCommand::SetChannels {
            joint: joint(input),
            channels: input.layout(),
        },
        12 => EditCommand::MoveJoint {
            joint: joint(input),
            to_index: input.below(4),
        },
        13 => {
            if input.flag() {
                EditCommand::SetFrameCount(input.frame_count())
            } else {
                EditCommand::SetFrameTime(input.frame_time_secs())
            }
        }
        14 => {
            let start = input.below(extent.frames);
            EditCommand::SetPin {
                index: input.below(3),
                pin: Pin {
                    joint: joint(input),
                    bones: input.below(4),
                    frames: start..start + input.below(extent.frames),
                    blend_in_frames: input.below(8),
                    blend_out_frames: input.below(8),
                    target: Vec3::new(input.value(), input.value(), input.value()),
                },
            }
        }
        15 => {
            if input.flag() {
                EditCommand::RemovePin {
                    index: input.below(3),
                }
            } else {
                EditCommand::BakePins
            }
        }
        16 => {
            let start = input.below(extent.frames);
            let end = start + input.below(extent.frames);
            let mut frame = start.saturating_sub(1);
            let keys = (0..input.below(6))
                .map(|_| {
                    frame += input.below(4);
                    (frame, input.value())
                })
                .collect();
            EditCommand::ReplaceKeys {
                channel: input.below(extent.channels),
                frames: start..end,
                keys,
                interpolation: input.interpolation(),
            }
        }
        _ if depth < 2 => {
            // Later commands of a batch are decoded against the character before the batch.
            let count = input.below(MAX_BATCH + 1);
            EditCommand::Batch(
                (0..count)
                    .map(|_| edit_command(input, session, depth + 1))
                    .collect(),
            )
        }
        _ => EditCommand::Batch(Vec::new()),
    }
}

/// Mostly the one character, sometimes one that is not there.
fn character(input: &mut Input<'_>) -> usize {
    usize::from(input.byte() % 16 == 15)
}

/// The file a save writes now, checked: it reads back to the baked clip, and saving the file
/// read back, unedited, gives the same bytes.
fn save(session: &mut Session) -> Vec<u8> {
    let state = &session.characters()[0];
    let bytes = state.saved_bytes();
    let baked = state.document.baked_clip();
    let text = || String::from_utf8_lossy(&bytes).into_owned();
    let reread = match read_bvh(bytes.clone()) {
        Ok(reread) => reread,
        Err(error) => panic!("a saved file does not read back: {error}\n{}", text()),
    };
    assert!(
        same_file_skeleton(&reread.clip.skeleton, &baked.skeleton),
        "the saved skeleton reads back differently:\n{}\nbaked: {:?}\nread back: {:?}",
        text(),
        baked.skeleton.joints(),
        reread.clip.skeleton.joints(),
    );
    assert!(
        reread.clip.motion == baked.motion,
        "the saved motion reads back differently:\n{}\nbaked: {:?}\nread back: {:?}",
        text(),
        baked.motion,
        reread.clip.motion,
    );
    let again = write_bvh(&reread.clip, Some(&reread.source), FrameOrigin::Same);
    assert!(
        again == bytes,
        "a saved file saved again unedited changes:\n{}\nagain:\n{}",
        text(),
        String::from_utf8_lossy(&again)
    );
    bytes
}

/// Whether two skeletons write the same HIERARCHY: the same structure, names and offsets, End
/// Sites' names aside (a file has none; the reader makes them from the parent's).
fn same_file_skeleton(a: &Skeleton, b: &Skeleton) -> bool {
    a.same_structure(b)
        && a.joints()
            .iter()
            .zip(b.joints())
            .all(|(a, b)| a.offset == b.offset && (a.is_end_site || a.name == b.name))
}

fn draw(session: &mut Session) {
    session.update_poses();
    let view = session.scene_view(ASPECT);
    let joints = session.characters()[0].document.skeleton().joints().len();
    // The figure, and each ghost's; each trail's segments and ticks.
    let ghosts = if session.ghost_settings().shown { MAX_GHOSTS } else { 0 };
    let trails = if session.trail_settings().shown { 8 * 2 * (MAX_TRAIL_POINTS + 1) } else { 0 };
    assert!(
        view.limbs.len() <= 4 * joints * (1 + ghosts) + trails,
        "{} limbs",
        view.limbs.len()
    );
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fuzz_target!(|data: &[u8]| {
    let mut input = Input { bytes: data };
    let start = usize::from(input.byte()) % (FILES.len() + Template::ALL.len());
    let mut session = match FILES.get(start) {
        Some((name, bytes)) => {
            let character = character_from_bytes(Path::new(name), bytes.to_vec())
                .unwrap_or_else(|error| panic!("a seed file does not read: {error}"));
            Session::new(vec![character], ASPECT)
        }
        None => {
            let mut session = Session::new(Vec::new(), ASPECT);
            session.apply(CharactersCommand::CreateCharacter {
                template: Template::ALL[start - FILES.len()],
                timing: Timing {
                    frame_count: 1 + input.below(8),
                    frame_time_secs: 1.0 / 30.0,
                },
                replace: true,
            });
            session
        }
    };
    assert_eq!(session.characters().len(), 1);
    let original = save(&mut session);
    if let Some((_, bytes)) = FILES.get(start) {
        assert!(original == *bytes, "an unedited file saves differently");
    }

    // `FUZZ_TRACE=1` prints the commands (to read a crash's input).
    let trace = std::env::var_os("FUZZ_TRACE").is_some();
    let mut saved_once = false;
    for _ in 0..MAX_COMMANDS {
        if input.is_empty() {
            break;
        }
        let extent = Extent::of(&session);
        let command: Command = match input.byte() % 20 {
            0..=5 => EditingCommand::Edit {
                character: character(&mut input),
                command: edit_command(&mut input, &session, 0),
            }
            .into(),
            6 => EditingCommand::Tweak {
                character: character(&mut input),
                channel: input.below(extent.channels),
                value: input.value(),
            }
            .into(),
            7 => EditingCommand::KeyTweaks.into(),
            8 => EditingCommand::KeyJoint {
                character: character(&mut input),
                joint: JointId(input.below(extent.joints) as u32),
            }
            .into(),
            9 => match input.byte() % 6 {
                0 => EditingCommand::DiscardTweaks.into(),
                1 => EditingCommand::SetAutoKey(input.flag()).into(),
                2 => EditingCommand::SetMirror(input.flag()).into(),
                3 => SelectionCommand::SetActiveCharacter(character(&mut input)).into(),
                4 => SelectionCommand::SelectJoint(None).into(),
                _ => SelectionCommand::SelectJoint(Some((
                    character(&mut input),
                    JointId(input.below(extent.joints) as u32),
                )))
                .into(),
            },
            10 => EditingCommand::BeginKeyDrag {
                character: character(&mut input),
                joint: input
                    .flag()
                    .then(|| JointId(input.below(extent.joints) as u32)),
                frame: input.below(extent.frames),
            }
            .into(),
            11 => EditingCommand::DragKeyTo(input.below(extent.frames)).into(),
            12 => EditingCommand::EndKeyDrag.into(),
            13 => EditingCommand::DeleteKeys {
                character: character(&mut input),
                joint: input
                    .flag()
                    .then(|| JointId(input.below(extent.joints) as u32)),
                frame: input.below(extent.frames),
            }
            .into(),
            14 => {
                if input.flag() {
                    EditingCommand::BeginEditGroup(character(&mut input)).into()
                } else {
                    EditingCommand::EndEditGroup(character(&mut input)).into()
                }
            }
            15 => EditingCommand::Undo.into(),
            16 => EditingCommand::Redo.into(),
            17 => match input.byte() % 16 {
                0 => PlaybackCommand::SeekFrame(input.below(extent.frames)).into(),
                1 => PlaybackCommand::SetRangeStartHere.into(),
                2 => PlaybackCommand::SetRangeEndHere.into(),
                3 => PlaybackCommand::ClearRange.into(),
                4 => PlaybackCommand::StepSpeed(i32::from(input.byte() as i8)).into(),
                5 => DisplayCommand::SetSampling(if input.flag() {
                    Sampling::Nearest
                } else {
                    Sampling::Linear
                })
                .into(),
                6 => DisplayCommand::SetCommonHeight(input.flag()).into(),
                7 => DisplayCommand::SetInPlace(input.flag()).into(),
                8 => CharactersCommand::SetScale(character(&mut input), input.value()).into(),
                9 => EditingCommand::Reach {
                    character: character(&mut input),
                    joint: JointId(input.below(extent.joints) as u32),
                    target: Vec3::new(input.value(), input.value(), input.value()),
                    bones: usize::from(input.byte() % 8),
                }
                .into(),
                10 => FeetCommand::FindContacts {
                    character: character(&mut input),
                    settings: ContactSettings::default(),
                }
                .into(),
                11 => FeetCommand::FixSliding {
                    character: character(&mut input),
                    fix: FixSliding {
                        feet: input.flag().then(|| vec![input.below(3)]),
                        frames: input.flag().then(|| {
                            let start = input.below(extent.frames);
                            start..start + input.below(extent.frames)
                        }),
                        settings: CleanupSettings {
                            blend_frames: input.below(8),
                            ..CleanupSettings::default()
                        },
                    },
                }
                .into(),
                12 => EditingCommand::PinJoint {
                    character: character(&mut input),
                    joint: JointId(input.below(extent.joints) as u32),
                    frames: input.flag().then(|| {
                        let start = input.below(extent.frames);
                        start..start + input.below(extent.frames)
                    }),
                }
                .into(),
                13 => {
                    let character = character(&mut input);
                    let contact = ContactId {
                        foot: input.below(3),
                        span: input.below(6),
                    };
                    let start = input.below(extent.frames);
                    let frames = start..start + input.below(extent.frames);
                    match input.byte() % 5 {
                        0 => FeetCommand::SetContactFrames { character, contact, frames },
                        1 => FeetCommand::AddContact { character, foot: contact.foot, frames },
                        2 => FeetCommand::DeleteContact { character, contact },
                        3 => FeetCommand::SelectContact { character, contact: Some(contact) },
                        _ => FeetCommand::ToggleFoot {
                            character,
                            joint: JointId(input.below(extent.joints) as u32),
                        },
                    }
                    .into()
                }
                14 => {
                    let character = character(&mut input);
                    let joints = if input.flag() {
                        Vec::new()
                    } else {
                        vec![JointId(input.below(extent.joints) as u32)]
                    };
                    let start = input.below(extent.frames);
                    let frames = start..start + input.below(extent.frames);
                    let channels = match input.byte() % 4 {
                        0 => ChannelChoice::ALL,
                        1 => ChannelChoice::ROTATIONS,
                        2 => ChannelChoice::POSITIONS,
                        _ => ChannelChoice::NONE.with(Channel::ALL[input.below(6)], true),
                    };
                    let settings = FilterSettings {
                        euler: input.flag(),
                        smoothing: match input.byte() % 3 {
                            0 => None,
                            1 => Some(Smoothing::Butterworth {
                                cutoff_hz: f64::from(input.value()),
                                order: if input.flag() {
                                    ButterworthOrder::Two
                                } else {
                                    ButterworthOrder::Four
                                },
                            }),
                            _ => Some(Smoothing::Gaussian {
                                sigma_frames: f64::from(input.value()),
                            }),
                        },
                        channels,
                    };
                    match input.byte() % 5 {
                        0 => CurvesCommand::Filter { character, joints, frames, settings },
                        1 => CurvesCommand::PreviewFilter { character, joints, frames, settings },
                        2 => CurvesCommand::Simplify {
                            character,
                            joints,
                            frames,
                            channels,
                            tolerance: SimplifyTolerance {
                                degrees: input.value(),
                                units: input.value(),
                            },
                        },
                        3 => CurvesCommand::Analyze(character),
                        _ => CurvesCommand::ClearPreview,
                    }
                    .into()
                }
                15 => match input.byte() % 3 {
                    0 => DisplayCommand::SetTrails(TrailSettings {
                        shown: input.flag(),
                        joints: match input.byte() % 3 {
                            0 => TrailJoints::Selected,
                            1 => TrailJoints::HandsAndFeet,
                            _ => TrailJoints::Named,
                        },
                        frames_each_side: input
                            .flag()
                            .then(|| usize::from(input.byte()) * usize::from(input.byte())),
                    })
                    .into(),
                    1 => DisplayCommand::SetGhosts(GhostSettings {
                        shown: input.flag(),
                        span: if input.flag() {
                            GhostSpan::Around {
                                count: usize::from(input.byte()),
                                spacing: usize::from(input.byte()),
                            }
                        } else {
                            GhostSpan::OverClip {
                                spacing: usize::from(input.byte()),
                            }
                        },
                    })
                    .into(),
                    _ => DisplayCommand::SetComparison(input.flag().then(|| CompareChoice {
                        a: character(&mut input),
                        b: if input.flag() {
                            CompareWith::AsLoaded
                        } else {
                            CompareWith::Character(character(&mut input))
                        },
                        align_roots: input.flag(),
                    }))
                    .into(),
                },
                _ => PlaybackCommand::StepFrames(i64::from(input.byte() as i8)).into(),
            },
            18 => {
                save(&mut session);
                saved_once = true;
                CharactersCommand::Saved {
                    character: 0,
                    path: PathBuf::from("saved.bvh"),
                }
                .into()
            }
            _ => {
                draw(&mut session);
                continue;
            }
        };
        let saving = matches!(command, Command::Characters(CharactersCommand::Saved { .. }));
        if trace {
            eprintln!("{command:?}");
        }
        session.apply(command);
        assert_eq!(session.characters().len(), 1);
        if saving {
            assert!(!session.has_unsaved_edits(), "dirty right after a save");
        }
    }
    draw(&mut session);
    session.apply(EditingCommand::EndKeyDrag);
    let edited = save(&mut session);

    // Undo everything: the original bytes come back.
    let redo_before = session.characters()[0].document.redo_step_count();
    let mut undone = 0;
    while session.characters()[0].document.can_undo() {
        assert!(undone <= 4 * MAX_COMMANDS, "undo does not end");
        session.apply(EditingCommand::Undo);
        undone += 1;
    }
    let after_undo = save(&mut session);
    assert!(
        after_undo == original,
        "undoing everything does not give the original back:\noriginal:\n{}\nafter undo:\n{}",
        text(&original),
        text(&after_undo)
    );
    if !saved_once {
        assert!(
            !session.has_unsaved_edits(),
            "dirty after undoing everything"
        );
    }
    draw(&mut session);

    // Redo what was undone: the edited bytes come back, and the steps undone before too.
    for _ in 0..undone {
        assert!(
            session.characters()[0].document.can_redo(),
            "a redo step is missing"
        );
        session.apply(EditingCommand::Redo);
    }
    assert_eq!(
        session.characters()[0].document.redo_step_count(),
        redo_before,
        "the redo steps there before undoing everything"
    );
    let after_redo = save(&mut session);
    assert!(
        after_redo == edited,
        "redoing everything does not give the edited file back:\nedited:\n{}\nafter redo:\n{}",
        text(&edited),
        text(&after_redo)
    );
});
