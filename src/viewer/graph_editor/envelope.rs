//! The graph editor's curves as per-column min/max envelopes: a curve's samples with a
//! pyramid of block minima and maxima, so that the lowest and highest value under any column
//! of pixels costs a few lookups however many frames it spans; and the envelopes of the
//! columns in view, kept until the view or the curve changes.

use std::ops::Range;

/// Frames per block of the pyramid's first level (below it, the samples are read).
const BASE_BLOCK_FRAMES: usize = 8;

/// One curve's samples (one value per frame) and the min/max pyramid over them.
#[derive(Clone, Debug, Default)]
pub struct CurveEnvelope {
    values: Vec<f32>,
    /// Level 0 holds the min and max of each block of [`BASE_BLOCK_FRAMES`] frames; each next
    /// level those of two blocks of the one before.
    levels: Vec<Vec<(f32, f32)>>,
    /// The lowest and highest value of the whole curve.
    whole: Option<(f32, f32)>,
}

/// The smaller and larger of two (min, max) pairs' ends.
fn merge((low, high): (f32, f32), (other_low, other_high): (f32, f32)) -> (f32, f32) {
    (low.min(other_low), high.max(other_high))
}

impl CurveEnvelope {
    /// The envelope of `values`, one per frame (values that are not finite are left out of
    /// the minima and maxima).
    pub fn new(values: Vec<f32>) -> CurveEnvelope {
        let mut levels: Vec<Vec<(f32, f32)>> = Vec::new();
        let mut level: Vec<(f32, f32)> = values
            .chunks(BASE_BLOCK_FRAMES)
            .map(|block| {
                block
                    .iter()
                    .filter(|value| value.is_finite())
                    .fold((f32::INFINITY, f32::NEG_INFINITY), |pair, &value| {
                        merge(pair, (value, value))
                    })
            })
            .collect();
        while level.len() > 1 {
            let next = level
                .chunks(2)
                .map(|pair| pair.iter().copied().fold(pair[0], merge))
                .collect();
            levels.push(std::mem::replace(&mut level, next));
        }
        let whole = level.first().copied().filter(|(low, high)| low <= high);
        levels.push(level);
        CurveEnvelope {
            values,
            levels,
            whole,
        }
    }

    /// Frames in the curve.
    pub fn len(&self) -> usize {
        self.values.len()
    }

    /// Whether it has no frames.
    pub fn is_empty(&self) -> bool {
        self.values.is_empty()
    }

    /// The samples, one per frame.
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The lowest and highest value of the whole curve; `None` when it has no finite value.
    pub fn whole_range(&self) -> Option<(f32, f32)> {
        self.whole
    }

    /// The lowest and highest sample on `frames` (clamped to the curve); `None` when none
    /// there is finite.
    pub fn min_max(&self, frames: Range<usize>) -> Option<(f32, f32)> {
        let (mut start, mut end) = (frames.start, frames.end.min(self.values.len()));
        let mut found = (f32::INFINITY, f32::NEG_INFINITY);
        let mut take = |value: f32| {
            if value.is_finite() {
                found = merge(found, (value, value));
            }
        };
        // The ragged ends, sample by sample, up to whole blocks.
        while start < end && start % BASE_BLOCK_FRAMES != 0 {
            take(self.values[start]);
            start += 1;
        }
        while start < end && end % BASE_BLOCK_FRAMES != 0 && end != self.values.len() {
            end -= 1;
            take(self.values[end]);
        }
        if start < end {
            // Whole blocks, climbing the pyramid (the last block may be short: it ends the
            // curve).
            let mut first = start / BASE_BLOCK_FRAMES;
            let mut last = end.div_ceil(BASE_BLOCK_FRAMES);
            for level in &self.levels {
                if first >= last {
                    break;
                }
                if first % 2 == 1 {
                    found = merge(found, level[first]);
                    first += 1;
                }
                if last % 2 == 1 {
                    last -= 1;
                    found = merge(found, level[last]);
                }
                first /= 2;
                last /= 2;
            }
        }
        (found.0 <= found.1).then_some(found)
    }

    /// The curve's value at a fractional frame, straight between samples (clamped to the
    /// ends).
    pub fn value_at(&self, frame: f64) -> Option<f32> {
        let last = self.values.len().checked_sub(1)?;
        let frame = frame.clamp(0.0, last as f64);
        let below = frame.floor() as usize;
        let above = (below + 1).min(last);
        let t = (frame - below as f64) as f32;
        Some(self.values[below] + (self.values[above] - self.values[below]) * t)
    }

    /// The lowest and highest point of the curve drawn straight between samples over the
    /// fractional frames `start..end`: the samples inside and the curve at both ends.
    pub fn span_min_max(&self, start: f64, end: f64) -> Option<(f32, f32)> {
        let last = self.values.len().checked_sub(1)? as f64;
        if end < 0.0 || start > last || end < start {
            return None;
        }
        let (start, end) = (start.max(0.0), end.min(last));
        let ends = [self.value_at(start)?, self.value_at(end)?];
        let mut found = (ends[0].min(ends[1]), ends[0].max(ends[1]));
        let inside = start.ceil() as usize..end.floor() as usize + 1;
        if let Some(pair) = self.min_max(inside) {
            found = merge(found, pair);
        }
        found.0.is_finite().then_some(found)
    }

    /// Fills `columns` with the envelope of `count` columns of pixels, the first starting at
    /// frame `first_frame`, each `frames_per_column` wide: each column's lowest and highest
    /// point, stretched to meet the next column's so that the band has no gaps. A column
    /// beyond the curve holds NaNs.
    pub fn columns(
        &self,
        first_frame: f64,
        frames_per_column: f64,
        count: usize,
        columns: &mut Vec<[f32; 2]>,
    ) {
        columns.clear();
        columns.extend((0..count).map(|column| {
            let start = first_frame + column as f64 * frames_per_column;
            self.span_min_max(start, start + frames_per_column)
                .map_or([f32::NAN; 2], |(low, high)| [low, high])
        }));
    }
}

/// What a set of cached columns was made for.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ColumnsKey {
    /// The column at the left edge, counted from frame 0 in columns: its first frame is
    /// `first_column * frames_per_column`.
    pub first_column: i64,
    /// Frames per column of pixels.
    pub frames_per_column: f64,
    /// Columns across.
    pub count: usize,
    /// The curve's revision they were read from.
    pub revision: u64,
}

/// A curve's envelope over the columns in view, made again only when the view or the curve
/// changes; when the view moves by whole columns, only the columns coming into view are made.
#[derive(Clone, Debug, Default)]
pub struct CachedColumns {
    key: Option<ColumnsKey>,
    columns: Vec<[f32; 2]>,
}

impl CachedColumns {
    /// The columns for `key`, read from `envelope` where they were not made before. Returns
    /// them and how many had to be made.
    pub fn get(&mut self, envelope: &CurveEnvelope, key: ColumnsKey) -> (&[[f32; 2]], usize) {
        let column = |index: usize| {
            let start = (key.first_column + index as i64) as f64 * key.frames_per_column;
            envelope
                .span_min_max(start, start + key.frames_per_column)
                .map_or([f32::NAN; 2], |(low, high)| [low, high])
        };
        let made = match self.key {
            Some(old) if old == key => 0,
            Some(old)
                if old.frames_per_column == key.frames_per_column
                    && old.count == key.count
                    && old.revision == key.revision
                    && (key.first_column - old.first_column).unsigned_abs() < key.count as u64 =>
            {
                let shift = key.first_column - old.first_column;
                let moved = shift.unsigned_abs() as usize;
                let count = key.count;
                if shift > 0 {
                    self.columns.rotate_left(moved);
                    for index in count - moved..count {
                        self.columns[index] = column(index);
                    }
                } else {
                    self.columns.rotate_right(moved);
                    for index in 0..moved {
                        self.columns[index] = column(index);
                    }
                }
                moved
            }
            _ => {
                self.columns.clear();
                self.columns.extend((0..key.count).map(column));
                key.count
            }
        };
        self.key = Some(key);
        (&self.columns, made)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn brute_min_max(values: &[f32], frames: Range<usize>) -> Option<(f32, f32)> {
        let end = frames.end.min(values.len());
        let slice = values.get(frames.start.min(end)..end)?;
        let finite = slice.iter().copied().filter(|value| value.is_finite());
        let low = finite.clone().reduce(f32::min)?;
        let high = finite.reduce(f32::max)?;
        Some((low, high))
    }

    #[test]
    fn a_column_over_many_frames_finds_its_spike() {
        let mut values = vec![0.0; 65_000];
        values[40_123] = 7.0;
        values[40_124] = -3.0;
        let envelope = CurveEnvelope::new(values);
        assert_eq!(envelope.min_max(0..65_000), Some((-3.0, 7.0)));
        assert_eq!(envelope.min_max(40_000..40_124), Some((0.0, 7.0)));
        assert_eq!(envelope.min_max(40_124..40_125), Some((-3.0, -3.0)));
        assert_eq!(envelope.min_max(50_000..60_000), Some((0.0, 0.0)));
        assert_eq!(envelope.min_max(70_000..80_000), None);
        assert_eq!(envelope.whole_range(), Some((-3.0, 7.0)));
        let mut columns = Vec::new();
        // 800 columns over the whole clip: the spike's column spans it, the others are flat.
        envelope.columns(0.0, 65_000.0 / 800.0, 800, &mut columns);
        let spike = (40_123.0 / (65_000.0 / 800.0)) as usize;
        assert_eq!(columns[spike], [-3.0, 7.0]);
        assert_eq!(columns[10], [0.0, 0.0]);
        // Past the end, nothing.
        envelope.columns(64_990.0, 1.0, 20, &mut columns);
        assert!(columns[15][0].is_nan());
    }

    #[test]
    fn between_samples_the_curve_is_straight() {
        let envelope = CurveEnvelope::new(vec![0.0, 10.0, 0.0]);
        assert_eq!(envelope.value_at(0.25), Some(2.5));
        assert_eq!(envelope.span_min_max(0.25, 0.5), Some((2.5, 5.0)));
        assert_eq!(envelope.span_min_max(0.5, 1.5), Some((5.0, 10.0)));
        assert_eq!(envelope.span_min_max(5.0, 6.0), None);
        assert_eq!(CurveEnvelope::new(Vec::new()).span_min_max(0.0, 1.0), None);
    }

    #[test]
    fn cached_columns_are_made_again_only_for_a_new_view_or_curve() {
        let envelope = CurveEnvelope::new((0..100).map(|frame| frame as f32).collect());
        let mut cache = CachedColumns::default();
        let key = ColumnsKey {
            first_column: 0,
            frames_per_column: 10.0,
            count: 10,
            revision: 1,
        };
        assert_eq!(cache.get(&envelope, key).1, 10);
        assert_eq!(cache.get(&envelope, key).1, 0);
        assert_eq!(cache.get(&envelope, key).0[3], [30.0, 40.0]);
        assert_eq!(
            cache.get(&envelope, ColumnsKey { revision: 2, ..key }).1,
            10
        );
        // Moving by whole columns makes only those coming into view, and gives what making
        // them all gives.
        for first_column in [2, -1, 5, 30] {
            let moved = ColumnsKey {
                first_column,
                revision: 2,
                ..key
            };
            let (columns, _) = cache.get(&envelope, moved);
            let columns = columns.to_vec();
            let mut fresh = CachedColumns::default();
            let (expected, made) = fresh.get(&envelope, moved);
            assert_eq!(made, 10);
            let same = columns
                .iter()
                .zip(expected)
                .all(|(a, b)| a == b || (a[0].is_nan() && b[0].is_nan()));
            assert!(same, "{first_column}: {columns:?} against {expected:?}");
        }
        let mut cache = CachedColumns::default();
        cache.get(&envelope, key);
        assert_eq!(
            cache
                .get(
                    &envelope,
                    ColumnsKey {
                        first_column: 3,
                        ..key
                    }
                )
                .1,
            3
        );
        assert_eq!(
            cache
                .get(
                    &envelope,
                    ColumnsKey {
                        first_column: 1,
                        ..key
                    }
                )
                .1,
            2
        );
    }

    proptest! {
        #[test]
        fn the_pyramid_gives_what_reading_every_sample_gives(
            values in proptest::collection::vec(
                prop_oneof![8 => -1000.0f32..1000.0, 1 => Just(f32::NAN)],
                0..300,
            ),
            start in 0..320usize,
            length in 0..320usize,
        ) {
            let envelope = CurveEnvelope::new(values.clone());
            let frames = start..start + length;
            prop_assert_eq!(envelope.min_max(frames.clone()), brute_min_max(&values, frames));
        }
    }
}
