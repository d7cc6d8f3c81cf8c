//! Recovery copies: what is kept of a document with unsaved edits so that a crash or a kill
//! loses none of them. A copy holds the document's [`Journal`] (every change since it was
//! made, so undo and redo come back too) and what it was made from: a file, named by its path
//! and a fingerprint of its bytes (or a copy of those bytes beside the recovery copy, once the
//! file on disk no longer holds them), a template, or the demo. This module knows the format,
//! writes copies atomically, and reads, checks and replays them; when and where they are
//! written is the viewer's business.
#![forbid(unsafe_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::Vec3;
use serde::{Deserialize, Serialize};

use crate::bvh::{SourceText, read_bvh};
use crate::edit::keys::MAX_FALLOFF_SECS;
use crate::edit::{
    Document, DocumentOrigin, EditCommand, Falloff, Interpolation, Journal, JournalEntry, Pin,
    Template, Timing,
};
use crate::motion::{ChannelLayout, JointId, RotationOrder};

/// The format this program writes; it reads this one and those back to
/// [`OLDEST_FORMAT_VERSION`], and a copy with another is set aside.
pub const FORMAT_VERSION: u32 = 2;
/// The oldest format this program reads: version 1 has no falloff in seconds, and its copies
/// come back with the falloff in frames they were made with.
pub const OLDEST_FORMAT_VERSION: u32 = 1;
/// The first field of every copy.
const MAGIC: &str = "bvh-studio recovery copy";
/// How a recovery copy's file name ends.
pub const COPY_SUFFIX: &str = ".recovery.json";
/// How the file holding a copy's source bytes ends (beside the copy, same stem).
pub const BASE_SUFFIX: &str = ".base.bvh";
/// What a copy that cannot be used is renamed to end with (it is kept, not deleted).
pub const SET_ASIDE_SUFFIX: &str = ".unreadable";

/// Why a recovery copy cannot be used.
#[derive(Debug, thiserror::Error)]
pub enum RecoveryError {
    /// The copy could not be read from disk.
    #[error("cannot read the recovery copy: {0}")]
    Io(#[from] std::io::Error),
    /// Not JSON, cut short, or not in the shape of a copy.
    #[error("the recovery copy is damaged (cut short or not a recovery copy): {0}")]
    Damaged(String),
    /// Written by a program with another format.
    #[error(
        "the recovery copy has format version {found}; this program reads versions {OLDEST_FORMAT_VERSION} to {FORMAT_VERSION}"
    )]
    WrongVersion {
        /// The copy's version.
        found: u32,
    },
    /// The source file is gone or its bytes are not the ones the edits were made on.
    #[error(
        "the file {path} changed since the edits were made (or is gone), so they no longer apply"
    )]
    SourceChanged {
        /// The source file.
        path: PathBuf,
    },
    /// The source file no longer reads as BVH.
    #[error("the file {path} no longer reads: {message}")]
    SourceUnreadable {
        /// The source file.
        path: PathBuf,
        /// The reader's error.
        message: String,
    },
    /// Replaying the edits did not give the document that was kept.
    #[error("the edits do not replay on their document: {0}")]
    Replay(String),
}

/// A cheap, stable fingerprint of a file's bytes: their length and their FNV-1a hash.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SourceFingerprint {
    /// Bytes in the file.
    pub len: u64,
    /// 64-bit FNV-1a hash of them.
    pub hash: u64,
}

impl SourceFingerprint {
    /// The fingerprint of `bytes`.
    pub fn of(bytes: &[u8]) -> SourceFingerprint {
        let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
        for &byte in bytes {
            hash ^= u64::from(byte);
            hash = hash.wrapping_mul(0x0000_0100_0000_01b3);
        }
        SourceFingerprint {
            len: bytes.len() as u64,
            hash,
        }
    }
}

/// What a copy's document was made from.
#[derive(Clone, Debug, PartialEq)]
pub enum RecoveryBase {
    /// The file read from `path`, whose bytes had `fingerprint`.
    File {
        /// Where it was read from.
        path: PathBuf,
        /// Its bytes then.
        fingerprint: SourceFingerprint,
    },
    /// A new character from a template (the journal's origin says which).
    Template,
    /// The demo clip.
    Demo,
}

/// Everything a recovery copy holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RecoveryCopy {
    /// The name the characters list showed.
    pub name: String,
    /// The document's file now (where Save writes), if it has one.
    pub path: Option<PathBuf>,
    /// What the document was made from.
    pub base: RecoveryBase,
    /// When the last change was made, in seconds since 1970 (UTC).
    pub last_change_unix_secs: u64,
    /// Undo steps the document had (an open group not counted).
    pub undo_steps: usize,
    /// Redo steps it had.
    pub redo_steps: usize,
    /// How it started and every change since.
    pub journal: Journal,
}

/// A document brought back from a copy, ready to go on stage.
#[derive(Clone, Debug)]
pub struct RestoredDocument {
    /// List name.
    pub name: String,
    /// Its file, if it has one.
    pub path: Option<PathBuf>,
    /// The source text, for faithful saving.
    pub source: Option<Arc<SourceText>>,
    /// The document, with its keys, skeleton changes and undo and redo history.
    pub document: Document,
}

impl PartialEq for RestoredDocument {
    fn eq(&self, other: &RestoredDocument) -> bool {
        let same_source = match (&self.source, &other.source) {
            (Some(a), Some(b)) => Arc::ptr_eq(a, b),
            (None, None) => true,
            _ => false,
        };
        same_source
            && (&self.name, &self.path, self.document.journal())
                == (&other.name, &other.path, other.document.journal())
    }
}

impl RecoveryCopy {
    /// A copy of `document` as it is now: its journal and its undo and redo counts.
    pub fn of_document(
        name: String,
        path: Option<PathBuf>,
        base: RecoveryBase,
        document: &Document,
        last_change_unix_secs: u64,
    ) -> RecoveryCopy {
        RecoveryCopy {
            name,
            path,
            base,
            last_change_unix_secs,
            undo_steps: document.undo_step_count(),
            redo_steps: document.redo_step_count(),
            journal: document.journal().clone(),
        }
    }

    /// The copy as the bytes of its file (JSON; floating-point numbers as their bits, so that
    /// they come back exactly).
    pub fn to_bytes(&self) -> Vec<u8> {
        let stored = StoredCopy::from(self);
        // Plain data without maps keyed by non-strings always serialises.
        serde_json::to_vec(&stored).unwrap_or_default()
    }

    /// Reads a copy from its file's bytes, checking its format.
    pub fn from_bytes(bytes: &[u8]) -> Result<RecoveryCopy, RecoveryError> {
        let header: StoredHeader = serde_json::from_slice(bytes)
            .map_err(|error| RecoveryError::Damaged(error.to_string()))?;
        if header.magic != MAGIC {
            return Err(RecoveryError::Damaged(format!(
                "it starts with {:?}, not {MAGIC:?}",
                header.magic
            )));
        }
        if !(OLDEST_FORMAT_VERSION..=FORMAT_VERSION).contains(&header.version) {
            return Err(RecoveryError::WrongVersion {
                found: header.version,
            });
        }
        let stored: StoredCopy = serde_json::from_slice(bytes)
            .map_err(|error| RecoveryError::Damaged(error.to_string()))?;
        RecoveryCopy::try_from(stored)
    }

    /// Reads a copy from `path`.
    pub fn read(path: &Path) -> Result<RecoveryCopy, RecoveryError> {
        RecoveryCopy::from_bytes(&std::fs::read(path)?)
    }

    /// Writes the copy to `path` atomically (a new file beside it, flushed to disk, renamed
    /// over it).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        crate::bvh::save_atomically(path, &self.to_bytes())
    }

    /// Number of changes in the history: undo steps and redo steps.
    pub fn edit_count(&self) -> usize {
        self.undo_steps + self.redo_steps
    }

    /// Rebuilds the document: reads what it was made from (for a file, `stored_base` when
    /// that holds the source bytes, else the file itself, either checked against the
    /// fingerprint), replays the journal on it, and checks the history it gives.
    pub fn restore(&self, stored_base: Option<&Path>) -> Result<RestoredDocument, RecoveryError> {
        let journal = &self.journal;
        let (mut document, source) = match &self.base {
            RecoveryBase::File { path, fingerprint } => {
                let bytes = source_bytes(path, *fingerprint, stored_base)?;
                let loaded = read_bvh(bytes).map_err(|error| RecoveryError::SourceUnreadable {
                    path: path.clone(),
                    message: error.to_string(),
                })?;
                (
                    Document::with_falloff(loaded.clip, journal.initial_falloff),
                    Some(Arc::new(loaded.source)),
                )
            }
            RecoveryBase::Template => match journal.origin {
                DocumentOrigin::Template { template, timing } => (
                    Document::new_character(template, timing)
                        .map_err(|error| RecoveryError::Replay(error.to_string()))?,
                    None,
                ),
                DocumentOrigin::Clip => {
                    return Err(RecoveryError::Damaged(
                        "a template copy without its template".to_owned(),
                    ));
                }
            },
            RecoveryBase::Demo => (
                Document::with_falloff(crate::demo::demo_clip(), journal.initial_falloff),
                None,
            ),
        };
        if document.falloff() != journal.initial_falloff {
            return Err(RecoveryError::Replay(
                "the document starts with another falloff".to_owned(),
            ));
        }
        let change_count = journal.entries.len();
        for (index, entry) in journal.entries.iter().enumerate() {
            document.replay(entry).map_err(|error| {
                RecoveryError::Replay(format!("change {} of {change_count}: {error}", index + 1))
            })?;
        }
        if (document.undo_step_count(), document.redo_step_count())
            != (self.undo_steps, self.redo_steps)
        {
            return Err(RecoveryError::Replay(format!(
                "the history has {} undo and {} redo steps, not {} and {}",
                document.undo_step_count(),
                document.redo_step_count(),
                self.undo_steps,
                self.redo_steps
            )));
        }
        // A drag cut short by the crash ends here.
        while document.is_grouping() {
            document.end_group();
        }
        Ok(RestoredDocument {
            name: self.name.clone(),
            path: self.path.clone(),
            source,
            document,
        })
    }
}

/// The source bytes the edits were made on: `stored_base` or the file at `path`, whichever
/// has `fingerprint`.
fn source_bytes(
    path: &Path,
    fingerprint: SourceFingerprint,
    stored_base: Option<&Path>,
) -> Result<Vec<u8>, RecoveryError> {
    for candidate in stored_base.into_iter().chain([path]) {
        // Only a file of the right length is read in full.
        let right_length = std::fs::metadata(candidate)
            .is_ok_and(|metadata| metadata.is_file() && metadata.len() == fingerprint.len);
        if right_length
            && let Ok(bytes) = std::fs::read(candidate)
            && SourceFingerprint::of(&bytes) == fingerprint
        {
            return Ok(bytes);
        }
    }
    Err(RecoveryError::SourceChanged {
        path: path.to_owned(),
    })
}

/// Renames a copy that cannot be used (and the source bytes stored beside it) so that it is
/// kept but not offered again; returns its new path.
pub fn set_aside(copy: &Path) -> std::io::Result<PathBuf> {
    let mut aside = copy.as_os_str().to_owned();
    aside.push(SET_ASIDE_SUFFIX);
    let aside = PathBuf::from(aside);
    std::fs::rename(copy, &aside)?;
    if let Some(base) = base_path_of(copy)
        && base.exists()
    {
        let mut base_aside = base.as_os_str().to_owned();
        base_aside.push(SET_ASIDE_SUFFIX);
        // The copy is set aside already; a base left behind is only a spare file.
        let _ = std::fs::rename(&base, PathBuf::from(base_aside));
    }
    Ok(aside)
}

/// Removes a copy and the source bytes stored beside it; a copy already gone is fine.
pub fn remove_copy(copy: &Path) -> std::io::Result<()> {
    if let Some(base) = base_path_of(copy) {
        match std::fs::remove_file(base) {
            Err(error) if error.kind() != std::io::ErrorKind::NotFound => return Err(error),
            _ => {}
        }
    }
    match std::fs::remove_file(copy) {
        Err(error) if error.kind() != std::io::ErrorKind::NotFound => Err(error),
        _ => Ok(()),
    }
}

/// Where the source bytes of the copy at `copy` are stored: the same name with
/// [`BASE_SUFFIX`] for [`COPY_SUFFIX`].
pub fn base_path_of(copy: &Path) -> Option<PathBuf> {
    let name = copy.file_name()?.to_str()?;
    let stem = name.strip_suffix(COPY_SUFFIX)?;
    Some(copy.with_file_name(format!("{stem}{BASE_SUFFIX}")))
}

// The stored shape: plain data, floats as bits.

#[derive(Deserialize)]
struct StoredHeader {
    magic: String,
    version: u32,
}

#[derive(Serialize, Deserialize)]
struct StoredCopy {
    magic: String,
    version: u32,
    name: String,
    path: Option<PathBuf>,
    base: StoredBase,
    last_change_unix_secs: u64,
    undo_steps: usize,
    redo_steps: usize,
    origin: StoredOrigin,
    initial_falloff: StoredFalloff,
    entries: Vec<StoredEntry>,
}

#[derive(Serialize, Deserialize)]
enum StoredBase {
    File {
        path: PathBuf,
        fingerprint: SourceFingerprint,
    },
    Template,
    Demo,
}

#[derive(Serialize, Deserialize)]
enum StoredOrigin {
    Clip,
    Template {
        template: StoredTemplate,
        frame_count: usize,
        frame_time_bits: u64,
    },
}

#[derive(Clone, Copy, Serialize, Deserialize)]
enum StoredTemplate {
    Root,
    Humanoid,
    Chain,
}

#[derive(Clone, Copy, Serialize, Deserialize)]
enum StoredFalloff {
    /// From format version 2 on.
    Seconds {
        secs_bits: u64,
    },
    Frames(usize),
    Hold,
}

#[derive(Clone, Copy, Serialize, Deserialize)]
enum StoredInterpolation {
    Linear,
    Smooth,
    Curve,
}

#[derive(Clone, Copy, Serialize, Deserialize)]
struct StoredLayout {
    positions: bool,
    /// The rotation channels' order, as in a CHANNELS line: "ZXY"...
    rotation_order: StoredOrder,
}

#[derive(Clone, Copy, Serialize, Deserialize)]
enum StoredOrder {
    Xyz,
    Xzy,
    Yxz,
    Yzx,
    Zxy,
    Zyx,
}

#[derive(Serialize, Deserialize)]
enum StoredEntry {
    Apply(StoredCommand),
    BeginGroup,
    EndGroup,
    Undo,
    Redo,
    MarkSaved,
}

#[derive(Serialize, Deserialize)]
enum StoredCommand {
    SetKey {
        channel: usize,
        frame: usize,
        value_bits: u32,
        interpolation: StoredInterpolation,
    },
    MoveKey {
        channel: usize,
        from_frame: usize,
        to_frame: usize,
    },
    DeleteKey {
        channel: usize,
        frame: usize,
    },
    SetKeyInterpolation {
        channel: usize,
        frame: usize,
        interpolation: StoredInterpolation,
    },
    SetFalloff(StoredFalloff),
    RenameJoint {
        joint: u32,
        name: String,
    },
    AddJoint {
        parent: u32,
        name: String,
        offset_bits: [u32; 3],
        channels: StoredLayout,
    },
    InsertJoint {
        above: u32,
        name: String,
    },
    DeleteJoint {
        joint: u32,
    },
    SetOffset {
        joint: u32,
        offset_bits: [u32; 3],
    },
    SetChannels {
        joint: u32,
        channels: StoredLayout,
    },
    MoveJoint {
        joint: u32,
        to_index: usize,
    },
    SetFrameCount(usize),
    SetFrameTime {
        secs_bits: u64,
    },
    SetKeys {
        channel: usize,
        /// `(frame, value bits)`.
        keys: Vec<(usize, u32)>,
        interpolation: StoredInterpolation,
    },
    ReplaceKeys {
        channel: usize,
        start: usize,
        end: usize,
        /// `(frame, value bits)`.
        keys: Vec<(usize, u32)>,
        interpolation: StoredInterpolation,
    },
    SetPin {
        index: usize,
        pin: StoredPin,
    },
    RemovePin {
        index: usize,
    },
    BakePins,
    Batch(Vec<StoredCommand>),
}

/// A pin as a recovery copy keeps it (the point's bits exactly).
#[derive(Serialize, Deserialize)]
struct StoredPin {
    joint: u32,
    bones: usize,
    start: usize,
    end: usize,
    blend_in_frames: usize,
    blend_out_frames: usize,
    target_bits: [u32; 3],
}

impl From<&Pin> for StoredPin {
    fn from(pin: &Pin) -> StoredPin {
        StoredPin {
            joint: pin.joint.0,
            bones: pin.bones,
            start: pin.frames.start,
            end: pin.frames.end,
            blend_in_frames: pin.blend_in_frames,
            blend_out_frames: pin.blend_out_frames,
            target_bits: vec3_bits(pin.target),
        }
    }
}

impl From<StoredPin> for Pin {
    fn from(pin: StoredPin) -> Pin {
        Pin {
            joint: JointId(pin.joint),
            bones: pin.bones,
            frames: pin.start..pin.end,
            blend_in_frames: pin.blend_in_frames,
            blend_out_frames: pin.blend_out_frames,
            target: vec3_of(pin.target_bits),
        }
    }
}

fn vec3_bits(vector: Vec3) -> [u32; 3] {
    vector.to_array().map(f32::to_bits)
}

fn vec3_of(bits: [u32; 3]) -> Vec3 {
    Vec3::from_array(bits.map(f32::from_bits))
}

impl From<Falloff> for StoredFalloff {
    fn from(falloff: Falloff) -> StoredFalloff {
        match falloff {
            Falloff::Seconds(secs) => StoredFalloff::Seconds {
                secs_bits: secs.to_bits(),
            },
            Falloff::Frames(frames) => StoredFalloff::Frames(frames),
            Falloff::Hold => StoredFalloff::Hold,
        }
    }
}

impl From<StoredFalloff> for Falloff {
    fn from(falloff: StoredFalloff) -> Falloff {
        match falloff {
            StoredFalloff::Seconds { secs_bits } => Falloff::Seconds(f64::from_bits(secs_bits)),
            StoredFalloff::Frames(frames) => Falloff::Frames(frames),
            StoredFalloff::Hold => Falloff::Hold,
        }
    }
}

impl From<Interpolation> for StoredInterpolation {
    fn from(interpolation: Interpolation) -> StoredInterpolation {
        match interpolation {
            Interpolation::Linear => StoredInterpolation::Linear,
            Interpolation::Smooth => StoredInterpolation::Smooth,
            Interpolation::Curve => StoredInterpolation::Curve,
        }
    }
}

impl From<StoredInterpolation> for Interpolation {
    fn from(interpolation: StoredInterpolation) -> Interpolation {
        match interpolation {
            StoredInterpolation::Linear => Interpolation::Linear,
            StoredInterpolation::Smooth => Interpolation::Smooth,
            StoredInterpolation::Curve => Interpolation::Curve,
        }
    }
}

impl From<ChannelLayout> for StoredLayout {
    fn from(layout: ChannelLayout) -> StoredLayout {
        StoredLayout {
            positions: layout.positions,
            rotation_order: match layout.rotation_order {
                RotationOrder::Xyz => StoredOrder::Xyz,
                RotationOrder::Xzy => StoredOrder::Xzy,
                RotationOrder::Yxz => StoredOrder::Yxz,
                RotationOrder::Yzx => StoredOrder::Yzx,
                RotationOrder::Zxy => StoredOrder::Zxy,
                RotationOrder::Zyx => StoredOrder::Zyx,
            },
        }
    }
}

impl From<StoredLayout> for ChannelLayout {
    fn from(layout: StoredLayout) -> ChannelLayout {
        ChannelLayout {
            positions: layout.positions,
            rotation_order: match layout.rotation_order {
                StoredOrder::Xyz => RotationOrder::Xyz,
                StoredOrder::Xzy => RotationOrder::Xzy,
                StoredOrder::Yxz => RotationOrder::Yxz,
                StoredOrder::Yzx => RotationOrder::Yzx,
                StoredOrder::Zxy => RotationOrder::Zxy,
                StoredOrder::Zyx => RotationOrder::Zyx,
            },
        }
    }
}

impl From<&EditCommand> for StoredCommand {
    fn from(command: &EditCommand) -> StoredCommand {
        match command {
            &EditCommand::SetKey {
                channel,
                frame,
                value,
                interpolation,
            } => StoredCommand::SetKey {
                channel,
                frame,
                value_bits: value.to_bits(),
                interpolation: interpolation.into(),
            },
            &EditCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            } => StoredCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            },
            &EditCommand::DeleteKey { channel, frame } => {
                StoredCommand::DeleteKey { channel, frame }
            }
            &EditCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation,
            } => StoredCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation: interpolation.into(),
            },
            &EditCommand::SetFalloff(falloff) => StoredCommand::SetFalloff(falloff.into()),
            EditCommand::RenameJoint { joint, name } => StoredCommand::RenameJoint {
                joint: joint.0,
                name: name.clone(),
            },
            EditCommand::AddJoint {
                parent,
                name,
                offset,
                channels,
            } => StoredCommand::AddJoint {
                parent: parent.0,
                name: name.clone(),
                offset_bits: vec3_bits(*offset),
                channels: (*channels).into(),
            },
            EditCommand::InsertJoint { above, name } => StoredCommand::InsertJoint {
                above: above.0,
                name: name.clone(),
            },
            &EditCommand::DeleteJoint { joint } => StoredCommand::DeleteJoint { joint: joint.0 },
            &EditCommand::SetOffset { joint, offset } => StoredCommand::SetOffset {
                joint: joint.0,
                offset_bits: vec3_bits(offset),
            },
            &EditCommand::SetChannels { joint, channels } => StoredCommand::SetChannels {
                joint: joint.0,
                channels: channels.into(),
            },
            &EditCommand::MoveJoint { joint, to_index } => StoredCommand::MoveJoint {
                joint: joint.0,
                to_index,
            },
            &EditCommand::SetFrameCount(frames) => StoredCommand::SetFrameCount(frames),
            &EditCommand::SetFrameTime(secs) => StoredCommand::SetFrameTime {
                secs_bits: secs.to_bits(),
            },
            EditCommand::SetKeys {
                channel,
                keys,
                interpolation,
            } => StoredCommand::SetKeys {
                channel: *channel,
                keys: keys
                    .iter()
                    .map(|&(frame, value)| (frame, value.to_bits()))
                    .collect(),
                interpolation: (*interpolation).into(),
            },
            EditCommand::ReplaceKeys {
                channel,
                frames,
                keys,
                interpolation,
            } => StoredCommand::ReplaceKeys {
                channel: *channel,
                start: frames.start,
                end: frames.end,
                keys: keys
                    .iter()
                    .map(|&(frame, value)| (frame, value.to_bits()))
                    .collect(),
                interpolation: (*interpolation).into(),
            },
            EditCommand::SetPin { index, pin } => StoredCommand::SetPin {
                index: *index,
                pin: pin.into(),
            },
            &EditCommand::RemovePin { index } => StoredCommand::RemovePin { index },
            EditCommand::BakePins => StoredCommand::BakePins,
            EditCommand::Batch(commands) => {
                StoredCommand::Batch(commands.iter().map(StoredCommand::from).collect())
            }
        }
    }
}

impl From<StoredCommand> for EditCommand {
    fn from(command: StoredCommand) -> EditCommand {
        match command {
            StoredCommand::SetKey {
                channel,
                frame,
                value_bits,
                interpolation,
            } => EditCommand::SetKey {
                channel,
                frame,
                value: f32::from_bits(value_bits),
                interpolation: interpolation.into(),
            },
            StoredCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            } => EditCommand::MoveKey {
                channel,
                from_frame,
                to_frame,
            },
            StoredCommand::DeleteKey { channel, frame } => {
                EditCommand::DeleteKey { channel, frame }
            }
            StoredCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation,
            } => EditCommand::SetKeyInterpolation {
                channel,
                frame,
                interpolation: interpolation.into(),
            },
            StoredCommand::SetFalloff(falloff) => EditCommand::SetFalloff(falloff.into()),
            StoredCommand::RenameJoint { joint, name } => EditCommand::RenameJoint {
                joint: JointId(joint),
                name,
            },
            StoredCommand::AddJoint {
                parent,
                name,
                offset_bits,
                channels,
            } => EditCommand::AddJoint {
                parent: JointId(parent),
                name,
                offset: vec3_of(offset_bits),
                channels: channels.into(),
            },
            StoredCommand::InsertJoint { above, name } => EditCommand::InsertJoint {
                above: JointId(above),
                name,
            },
            StoredCommand::DeleteJoint { joint } => EditCommand::DeleteJoint {
                joint: JointId(joint),
            },
            StoredCommand::SetOffset { joint, offset_bits } => EditCommand::SetOffset {
                joint: JointId(joint),
                offset: vec3_of(offset_bits),
            },
            StoredCommand::SetChannels { joint, channels } => EditCommand::SetChannels {
                joint: JointId(joint),
                channels: channels.into(),
            },
            StoredCommand::MoveJoint { joint, to_index } => EditCommand::MoveJoint {
                joint: JointId(joint),
                to_index,
            },
            StoredCommand::SetFrameCount(frames) => EditCommand::SetFrameCount(frames),
            StoredCommand::SetFrameTime { secs_bits } => {
                EditCommand::SetFrameTime(f64::from_bits(secs_bits))
            }
            StoredCommand::SetKeys {
                channel,
                keys,
                interpolation,
            } => EditCommand::SetKeys {
                channel,
                keys: keys
                    .into_iter()
                    .map(|(frame, bits)| (frame, f32::from_bits(bits)))
                    .collect(),
                interpolation: interpolation.into(),
            },
            StoredCommand::ReplaceKeys {
                channel,
                start,
                end,
                keys,
                interpolation,
            } => EditCommand::ReplaceKeys {
                channel,
                frames: start..end,
                keys: keys
                    .into_iter()
                    .map(|(frame, bits)| (frame, f32::from_bits(bits)))
                    .collect(),
                interpolation: interpolation.into(),
            },
            StoredCommand::SetPin { index, pin } => EditCommand::SetPin {
                index,
                pin: pin.into(),
            },
            StoredCommand::RemovePin { index } => EditCommand::RemovePin { index },
            StoredCommand::BakePins => EditCommand::BakePins,
            StoredCommand::Batch(commands) => {
                EditCommand::Batch(commands.into_iter().map(EditCommand::from).collect())
            }
        }
    }
}

impl From<&RecoveryCopy> for StoredCopy {
    fn from(copy: &RecoveryCopy) -> StoredCopy {
        let journal = &copy.journal;
        StoredCopy {
            magic: MAGIC.to_owned(),
            version: FORMAT_VERSION,
            name: copy.name.clone(),
            path: copy.path.clone(),
            base: match &copy.base {
                RecoveryBase::File { path, fingerprint } => StoredBase::File {
                    path: path.clone(),
                    fingerprint: *fingerprint,
                },
                RecoveryBase::Template => StoredBase::Template,
                RecoveryBase::Demo => StoredBase::Demo,
            },
            last_change_unix_secs: copy.last_change_unix_secs,
            undo_steps: copy.undo_steps,
            redo_steps: copy.redo_steps,
            origin: match journal.origin {
                DocumentOrigin::Clip => StoredOrigin::Clip,
                DocumentOrigin::Template { template, timing } => StoredOrigin::Template {
                    template: match template {
                        Template::Root => StoredTemplate::Root,
                        Template::Humanoid => StoredTemplate::Humanoid,
                        Template::Chain => StoredTemplate::Chain,
                    },
                    frame_count: timing.frame_count,
                    frame_time_bits: timing.frame_time_secs.to_bits(),
                },
            },
            initial_falloff: journal.initial_falloff.into(),
            entries: journal
                .entries
                .iter()
                .map(|entry| match entry {
                    JournalEntry::Apply(command) => StoredEntry::Apply(command.into()),
                    JournalEntry::BeginGroup => StoredEntry::BeginGroup,
                    JournalEntry::EndGroup => StoredEntry::EndGroup,
                    JournalEntry::Undo => StoredEntry::Undo,
                    JournalEntry::Redo => StoredEntry::Redo,
                    JournalEntry::MarkSaved => StoredEntry::MarkSaved,
                })
                .collect(),
        }
    }
}

impl TryFrom<StoredCopy> for RecoveryCopy {
    type Error = RecoveryError;

    fn try_from(stored: StoredCopy) -> Result<RecoveryCopy, RecoveryError> {
        let origin = match stored.origin {
            StoredOrigin::Clip => DocumentOrigin::Clip,
            StoredOrigin::Template {
                template,
                frame_count,
                frame_time_bits,
            } => DocumentOrigin::Template {
                template: match template {
                    StoredTemplate::Root => Template::Root,
                    StoredTemplate::Humanoid => Template::Humanoid,
                    StoredTemplate::Chain => Template::Chain,
                },
                timing: Timing {
                    frame_count,
                    frame_time_secs: f64::from_bits(frame_time_bits),
                },
            },
        };
        let initial_falloff = Falloff::from(stored.initial_falloff);
        if let Falloff::Seconds(secs) = initial_falloff
            && !initial_falloff.is_valid()
        {
            return Err(RecoveryError::Damaged(format!(
                "its falloff of {secs} s is not a time from 0 to {MAX_FALLOFF_SECS} s"
            )));
        }
        let base = match stored.base {
            StoredBase::File { path, fingerprint } => RecoveryBase::File { path, fingerprint },
            StoredBase::Template => RecoveryBase::Template,
            StoredBase::Demo => RecoveryBase::Demo,
        };
        Ok(RecoveryCopy {
            name: stored.name,
            path: stored.path,
            base,
            last_change_unix_secs: stored.last_change_unix_secs,
            undo_steps: stored.undo_steps,
            redo_steps: stored.redo_steps,
            journal: Journal {
                origin,
                initial_falloff,
                entries: stored
                    .entries
                    .into_iter()
                    .map(|entry| match entry {
                        StoredEntry::Apply(command) => JournalEntry::Apply(command.into()),
                        StoredEntry::BeginGroup => JournalEntry::BeginGroup,
                        StoredEntry::EndGroup => JournalEntry::EndGroup,
                        StoredEntry::Undo => JournalEntry::Undo,
                        StoredEntry::Redo => JournalEntry::Redo,
                        StoredEntry::MarkSaved => JournalEntry::MarkSaved,
                    })
                    .collect(),
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bvh::{FrameOrigin, write_bvh};
    use crate::edit::Interpolation;

    /// A small take: a root with positions and an arm of two joints, ten frames of numbers in
    /// several forms.
    fn take_text() -> String {
        let mut text = String::from(
            "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT Arm\n  {\n    OFFSET 1.5 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    JOINT Hand\n    {\n      OFFSET 1 0 0\n      CHANNELS 3 Zrotation Xrotation Yrotation\n      End Site\n      {\n        OFFSET 0.5 0 0\n      }\n    }\n  }\n}\nMOTION\nFrames: 10\nFrame Time: 0.0333333\n",
        );
        for frame in 0..10 {
            let row: Vec<String> = (0..12)
                .map(|channel| format!("{:.4}", frame as f32 * 0.7 - channel as f32 * 1.25))
                .collect();
            text.push_str(&row.join(" "));
            text.push('\n');
        }
        text
    }

    fn key(channel: usize, frame: usize, value: f32) -> EditCommand {
        EditCommand::SetKey {
            channel,
            frame,
            value,
            interpolation: Interpolation::Smooth,
        }
    }

    /// A document with keys, a drag group, a rename, skeleton changes, a save, a pin, and
    /// undone steps left to redo (the pin's baking and the frame time).
    fn edited(document: &mut Document) {
        document.apply(key(3, 2, 12.5)).expect("key");
        document.begin_group();
        for value in [1.0, 2.0, 3.1] {
            document.apply(key(7, 5, value)).expect("drag");
        }
        document.end_group();
        let arm = document.find_joint("Arm").expect("arm");
        document
            .apply(EditCommand::RenameJoint {
                joint: arm,
                name: "LeftArm".to_owned(),
            })
            .expect("rename");
        document.mark_saved();
        let hand = document.find_joint("Hand").expect("hand");
        document
            .apply(EditCommand::AddJoint {
                parent: hand,
                name: "Finger".to_owned(),
                offset: Vec3::new(0.25, -0.0, 0.1),
                channels: ChannelLayout::ROOT,
            })
            .expect("add");
        let finger = document.find_joint("Finger").expect("finger");
        document
            .apply(EditCommand::SetOffset {
                joint: finger,
                offset: Vec3::new(0.3, 0.1, -0.2),
            })
            .expect("offset");
        document
            .apply(EditCommand::Batch(vec![
                key(0, 9, -4.0),
                EditCommand::SetFalloff(Falloff::Frames(3)),
            ]))
            .expect("batch");
        let hand = document.find_joint("Hand").expect("hand");
        document
            .apply(EditCommand::SetPin {
                index: 0,
                pin: Pin {
                    joint: hand,
                    bones: 1,
                    frames: 2..6,
                    blend_in_frames: 1,
                    blend_out_frames: 2,
                    target: Vec3::new(2.1, 0.45, -0.3),
                },
            })
            .expect("pin");
        document.apply(EditCommand::BakePins).expect("baked");
        document
            .apply(EditCommand::SetKeys {
                channel: 4,
                keys: vec![(1, 2.5), (3, -0.0), (8, 7.25)],
                interpolation: Interpolation::Linear,
            })
            .expect("keys at once");
        document
            .apply(EditCommand::ReplaceKeys {
                channel: 4,
                frames: 2..9,
                keys: vec![(2, 1.5), (6, -3.25)],
                interpolation: Interpolation::Curve,
            })
            .expect("keys replaced");
        document
            .apply(EditCommand::SetFalloff(Falloff::Seconds(0.35)))
            .expect("a falloff in seconds");
        document
            .apply(EditCommand::SetFrameTime(0.04))
            .expect("time");
        assert!(document.undo());
        assert!(document.undo());
    }

    fn saved(document: &Document, source: Option<&SourceText>) -> Vec<u8> {
        match source {
            Some(source) => write_bvh(&document.baked_clip(), Some(source), FrameOrigin::Same),
            None => write_bvh(&document.baked_clip(), None, FrameOrigin::New),
        }
    }

    fn copy_of(document: &Document, base: RecoveryBase, path: Option<PathBuf>) -> RecoveryCopy {
        RecoveryCopy::of_document("take.bvh".to_owned(), path, base, document, 1_800_000_000)
    }

    /// Saves, undoes and redoes both documents step by step, checking they stay the same.
    fn assert_same_history(
        original: &mut Document,
        restored: &mut Document,
        source: Option<&SourceText>,
    ) {
        original.end_group();
        assert_eq!(saved(original, source), saved(restored, source));
        assert_eq!(original.is_dirty(), restored.is_dirty());
        let mut undone = 0;
        while original.can_undo() {
            assert!(original.undo() && restored.undo());
            assert_eq!(saved(original, source), saved(restored, source));
            assert_eq!(
                original.is_dirty(),
                restored.is_dirty(),
                "after {undone} undos"
            );
            undone += 1;
        }
        assert!(!restored.can_undo());
        while original.can_redo() {
            assert!(original.redo() && restored.redo());
            assert_eq!(saved(original, source), saved(restored, source));
        }
        assert!(!restored.can_redo());
        assert!(undone >= 5, "{undone}");
    }

    #[test]
    fn a_copy_of_a_file_brings_back_the_document_and_its_history() {
        let folder = tempfile::tempdir().expect("temp");
        let path = folder.path().join("take.bvh");
        std::fs::write(&path, take_text()).expect("written");
        let loaded = read_bvh(std::fs::read(&path).expect("read")).expect("reads");
        let mut document = Document::new(loaded.clip);
        edited(&mut document);
        let fingerprint = SourceFingerprint::of(loaded.source.bytes());
        let base = RecoveryBase::File {
            path: path.clone(),
            fingerprint,
        };
        let copy = copy_of(&document, base, Some(folder.path().join("later.bvh")));
        let copy_path = folder.path().join(format!("1-2-d0{COPY_SUFFIX}"));
        copy.write(&copy_path).expect("written");
        let read = RecoveryCopy::read(&copy_path).expect("reads back");
        assert_eq!(read, copy);
        assert_eq!((read.undo_steps, read.redo_steps), (10, 2));
        let mut restored = read.restore(None).expect("restores");
        assert_eq!(restored.name, "take.bvh");
        assert_eq!(restored.path, Some(folder.path().join("later.bvh")));
        let source = restored.source.clone().expect("the file's text");
        assert_eq!(source.bytes(), loaded.source.bytes());
        assert_same_history(&mut document, &mut restored.document, Some(&source));
    }

    #[test]
    fn a_new_character_and_the_demo_are_recoverable_without_a_file() {
        let timing = Timing {
            frame_count: 24,
            frame_time_secs: 1.0 / 24.0,
        };
        let mut document = Document::new_character(Template::Humanoid, timing).expect("new");
        document.apply(key(5, 3, 30.0)).expect("key");
        let toe = document.find_joint("LeftToeBase").expect("toe");
        document
            .apply(EditCommand::InsertJoint {
                above: toe,
                name: "Ball".to_owned(),
            })
            .expect("insert");
        document
            .apply(EditCommand::SetFrameCount(30))
            .expect("longer");
        assert!(document.undo());
        // A drag cut short by the crash.
        document.begin_group();
        document.apply(key(1, 1, 0.125)).expect("dragging");
        let copy = copy_of(&document, RecoveryBase::Template, None);
        let read = RecoveryCopy::from_bytes(&copy.to_bytes()).expect("reads");
        let mut restored = read.restore(None).expect("restores");
        assert!(restored.source.is_none());
        assert!(!restored.document.is_grouping(), "the cut-short drag ends");
        assert_eq!(
            restored.document.key_at(1, 1).map(|key| key.value),
            Some(0.125)
        );
        assert_eq!(restored.document.undo_step_count(), 3);
        assert_eq!(restored.document.frame_count(), 24);
        document.apply(key(8, 1, 2.0)).expect("key");
        restored.document.apply(key(8, 1, 2.0)).expect("key");
        let mut rows = (Vec::new(), Vec::new());
        document.evaluated_row(1, &mut rows.0);
        restored.document.evaluated_row(1, &mut rows.1);
        assert_eq!(rows.0, rows.1);
        assert_eq!(saved(&document, None), saved(&restored.document, None));

        let mut demo = Document::new(crate::demo::demo_clip());
        demo.apply(key(10, 40, 15.0)).expect("key");
        let copy = copy_of(&demo, RecoveryBase::Demo, None);
        let restored = RecoveryCopy::from_bytes(&copy.to_bytes())
            .expect("reads")
            .restore(None)
            .expect("restores");
        assert_eq!(saved(&demo, None), saved(&restored.document, None));
    }

    #[test]
    fn damaged_foreign_and_outdated_copies_are_refused_with_a_reason() {
        let mut document = Document::new(crate::demo::demo_clip());
        document.apply(key(10, 40, 15.0)).expect("key");
        let bytes = copy_of(&document, RecoveryBase::Demo, None).to_bytes();
        for cut in [0, 1, bytes.len() / 2, bytes.len() - 1] {
            let error = RecoveryCopy::from_bytes(&bytes[..cut]).expect_err("cut short");
            assert!(matches!(error, RecoveryError::Damaged(_)), "{error}");
            assert!(error.to_string().contains("damaged"), "{error}");
        }
        let text = String::from_utf8(bytes.clone()).expect("JSON text");
        let newer = text.replace(&format!("\"version\":{FORMAT_VERSION}"), "\"version\":99");
        assert_ne!(newer, text);
        let error = RecoveryCopy::from_bytes(newer.as_bytes()).expect_err("another version");
        assert!(matches!(error, RecoveryError::WrongVersion { found: 99 }));
        assert!(error.to_string().contains("version 99"), "{error}");
        let foreign = text.replace(MAGIC, "some other program");
        assert!(matches!(
            RecoveryCopy::from_bytes(foreign.as_bytes()),
            Err(RecoveryError::Damaged(_))
        ));
        assert!(matches!(
            RecoveryCopy::from_bytes(br#"{"magic": "bvh-studio recovery copy", "version": 1}"#),
            Err(RecoveryError::Damaged(_))
        ));
        // A journal that does not fit its document: a key on a channel the demo lacks.
        let mut alien = copy_of(&document, RecoveryBase::Demo, None);
        alien
            .journal
            .entries
            .push(JournalEntry::Apply(key(100_000, 0, 1.0)));
        let error = alien.restore(None).expect_err("does not replay");
        assert!(matches!(error, RecoveryError::Replay(_)), "{error}");
        let mut miscounted = copy_of(&document, RecoveryBase::Demo, None);
        miscounted.undo_steps += 1;
        assert!(matches!(
            miscounted.restore(None),
            Err(RecoveryError::Replay(_))
        ));
    }

    #[test]
    fn a_version_one_copy_comes_back_with_its_falloff_in_frames_and_a_bad_time_is_refused() {
        let mut document = Document::with_falloff(crate::demo::demo_clip(), Falloff::Frames(10));
        document.apply(key(10, 40, 15.0)).expect("key");
        document
            .apply(EditCommand::SetFalloff(Falloff::Hold))
            .expect("hold");
        let mut json: serde_json::Value =
            serde_json::from_slice(&copy_of(&document, RecoveryBase::Demo, None).to_bytes())
                .expect("JSON");
        assert_eq!(json["initial_falloff"], serde_json::json!({"Frames": 10}));
        // What the program wrote before falloffs in seconds.
        json["version"] = serde_json::json!(1);
        let old = serde_json::to_vec(&json).expect("JSON");
        let mut restored = RecoveryCopy::from_bytes(&old)
            .expect("version 1 reads")
            .restore(None)
            .expect("restores");
        assert_eq!(
            restored.document.journal().initial_falloff,
            Falloff::Frames(10)
        );
        assert_eq!(restored.document.falloff(), Falloff::Hold);
        assert!(restored.document.undo());
        assert_eq!(restored.document.falloff(), Falloff::Frames(10));
        // A time that is no time is refused as damage, not replayed.
        json["version"] = serde_json::json!(FORMAT_VERSION);
        json["initial_falloff"] = serde_json::json!({"Seconds": {"secs_bits": f64::NAN.to_bits()}});
        let error = RecoveryCopy::from_bytes(&serde_json::to_vec(&json).expect("JSON"))
            .expect_err("not a time");
        assert!(matches!(error, RecoveryError::Damaged(_)), "{error}");
        assert!(error.to_string().contains("falloff of NaN s"), "{error}");
    }

    #[test]
    fn a_changed_source_is_refused_unless_its_bytes_were_kept() {
        let folder = tempfile::tempdir().expect("temp");
        let path = folder.path().join("take.bvh");
        std::fs::write(&path, take_text()).expect("written");
        let original = std::fs::read(&path).expect("read");
        let loaded = read_bvh(original.clone()).expect("reads");
        let mut document = Document::new(loaded.clip);
        document.apply(key(3, 2, 12.5)).expect("key");
        let base = RecoveryBase::File {
            path: path.clone(),
            fingerprint: SourceFingerprint::of(&original),
        };
        let copy = copy_of(&document, base, Some(path.clone()));
        // Saved over (the same length, one digit changed), then gone.
        let mut changed = original.clone();
        let last_digit = changed
            .iter()
            .rposition(u8::is_ascii_digit)
            .expect("a digit");
        changed[last_digit] = if changed[last_digit] == b'9' {
            b'8'
        } else {
            b'9'
        };
        std::fs::write(&path, &changed).expect("changed");
        let error = copy.restore(None).expect_err("changed");
        assert!(
            matches!(error, RecoveryError::SourceChanged { .. }),
            "{error}"
        );
        assert!(error.to_string().contains("take.bvh"), "{error}");
        std::fs::remove_file(&path).expect("removed");
        assert!(matches!(
            copy.restore(None),
            Err(RecoveryError::SourceChanged { .. })
        ));
        // The bytes kept beside the copy bring it back.
        let copy_path = folder.path().join(format!("1-2-d0{COPY_SUFFIX}"));
        let kept = base_path_of(&copy_path).expect("a base name");
        std::fs::write(&kept, &original).expect("kept");
        let restored = copy
            .restore(Some(&kept))
            .expect("restores from the kept bytes");
        assert_eq!(
            saved(&document, Some(&loaded.source)),
            saved(&restored.document, restored.source.as_deref())
        );
        // A copy set aside keeps its name with a suffix, and its base with it.
        copy.write(&copy_path).expect("written");
        let aside = set_aside(&copy_path).expect("set aside");
        assert!(aside.to_string_lossy().ends_with(SET_ASIDE_SUFFIX));
        assert!(aside.exists() && !copy_path.exists() && !kept.exists());
        assert!(RecoveryCopy::read(&aside).is_ok(), "set aside, not changed");
    }

    #[test]
    fn fingerprints_tell_bytes_apart() {
        assert_eq!(SourceFingerprint::of(b"abc"), SourceFingerprint::of(b"abc"));
        assert_ne!(SourceFingerprint::of(b"abc"), SourceFingerprint::of(b"abd"));
        assert_eq!(SourceFingerprint::of(b"").hash, 0xcbf2_9ce4_8422_2325);
    }
}
