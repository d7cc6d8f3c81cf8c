//! Hostile BVH files made on the fly: each is small enough to write in a moment, and each broke
//! a layer of the program once (an allocation sized by the file, recursion on depth, a token too
//! long to show). Shared by the command-line tests and the window tests.

#![allow(dead_code)]

use std::path::{Path, PathBuf};

/// One hostile file: a name for messages and its bytes.
pub struct HostileFile {
    /// What the file is, in a few words (also its file name, with `.bvh`).
    pub name: &'static str,
    /// The file's text.
    pub bytes: Vec<u8>,
}

impl HostileFile {
    /// Writes the file into `folder` and gives its path.
    pub fn write_into(&self, folder: &Path) -> PathBuf {
        let path = folder.join(format!("{}.bvh", self.name));
        std::fs::write(&path, &self.bytes).expect("the test folder is writable");
        path
    }
}

/// A hip joint with an End Site and one frame of three rotations, up to the first value.
const SMALL_SKELETON_TO_FIRST_VALUE: &str = "HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n\
    CHANNELS 3 Zrotation Xrotation Yrotation\nEnd Site\n{\nOFFSET 0 10 0\n}\n}\nMOTION\n\
    Frames: 1\nFrame Time: 0.1\n";

/// A chain of `depth` joints one unit apart, each the only child of the one before, one frame.
pub fn deep_skeleton(depth: usize) -> HostileFile {
    let mut text = String::from("HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 1 Zrotation\n");
    for level in 1..depth {
        text.push_str(&format!(
            "JOINT J{level}\n{{\nOFFSET 0 1 0\nCHANNELS 1 Zrotation\n"
        ));
    }
    text.push_str("End Site\n{\nOFFSET 0 1 0\n}\n");
    for _ in 0..depth {
        text.push_str("}\n");
    }
    text.push_str("MOTION\nFrames: 1\nFrame Time: 0.1\n");
    text.push_str(&"0 ".repeat(depth));
    text.push('\n');
    HostileFile {
        name: "deep_skeleton",
        bytes: text.into_bytes(),
    }
}

/// A root with `joints - 1` children of six channels each (`6 * joints` channels in all),
/// then `lines` lines that are nearly empty: blank, spaces only, or one number.
pub fn wide_header_over_near_empty_rows(joints: usize, lines: usize) -> HostileFile {
    let mut text = String::from("HIERARCHY\nROOT Root\n{\nOFFSET 0 0 0\n");
    text.push_str("CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n");
    for joint in 1..joints {
        text.push_str(&format!(
            "JOINT J{joint}\n{{\nOFFSET 1 0 0\n\
             CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n\
             End Site\n{{\nOFFSET 0 1 0\n}}\n}}\n"
        ));
    }
    text.push_str("}\nMOTION\nFrames: 2000000\nFrame Time: 0.0333333\n");
    for line in 0..lines {
        text.push_str(match line % 3 {
            0 => "\n",
            1 => " \n",
            _ => "1\n",
        });
    }
    HostileFile {
        name: "wide_header_over_near_empty_rows",
        bytes: text.into_bytes(),
    }
}

/// A small valid skeleton whose first frame holds one number `length` bytes long.
pub fn long_number_token(length: usize) -> HostileFile {
    let mut text = format!("{SMALL_SKELETON_TO_FIRST_VALUE}1");
    text.push_str(&"7".repeat(length));
    text.push_str(" 0 0\n");
    HostileFile {
        name: "long_number_token",
        bytes: text.into_bytes(),
    }
}

/// A joint whose name is `length` bytes long.
pub fn long_joint_name(length: usize) -> HostileFile {
    let mut text = String::from("HIERARCHY\nROOT ");
    text.push_str(&"N".repeat(length));
    text.push_str(
        "\n{\nOFFSET 0 0 0\nCHANNELS 3 Zrotation Xrotation Yrotation\n\
         End Site\n{\nOFFSET 0 10 0\n}\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n0 0 0\n",
    );
    HostileFile {
        name: "long_joint_name",
        bytes: text.into_bytes(),
    }
}

/// A keyword position holding one word `length` bytes long.
pub fn long_keyword_token(length: usize) -> HostileFile {
    let mut text = String::from("HIERARCHY\nROOT Hips\n{\nOFFSET 0 0 0\n");
    text.push_str(&"X".repeat(length));
    text.push_str("\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n\n");
    HostileFile {
        name: "long_keyword_token",
        bytes: text.into_bytes(),
    }
}

/// A small skeleton followed by `lines` lines of text that are not numbers.
pub fn junk_after_frames(lines: usize) -> HostileFile {
    let mut text = format!("{SMALL_SKELETON_TO_FIRST_VALUE}0 0 0\n");
    for _ in 0..lines {
        text.push_str("junk 1 2\n");
    }
    HostileFile {
        name: "junk_after_frames",
        bytes: text.into_bytes(),
    }
}

/// Every hostile file, at the sizes the issue that found them named (about 7 to 20 MB each).
pub fn all() -> Vec<HostileFile> {
    vec![
        deep_skeleton(200_000),
        wide_header_over_near_empty_rows(10_000, 2_000_000),
        long_number_token(20 << 20),
        long_joint_name(20 << 20),
        long_keyword_token(20 << 20),
        junk_after_frames(1_000_000),
    ]
}
