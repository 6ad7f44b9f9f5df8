//! Batches of training decisions: windows of consecutive decisions of one episode, whose frames are encoded once
//! and give each decision its own frame, its privileged Pilot input (the next frame) and its Pilot target (the
//! frame after that).
//!
//! A window can be **mirrored** (training augmentation): its frames are flipped left to right, TURN_LEFT and
//! TURN_RIGHT swap in its labels and previous actions, and the words "left" and "right" swap in its instruction.
//! That is the same decision in the mirror image of the house, which is a house too; the ego cameras sit on the
//! body's mid-plane, so the flipped frame is the frame the mirrored robot would see.
//!
//! A window can be **shifted** (training augmentation against a small encoder learning pixel positions by
//! heart): every frame of the window, and its depth, is read at an offset of a few pixels, the border pixels
//! repeated where the offset uncovers the image. The labels stay: a camera a few pixels off would take the same
//! action.

use candle_core::{Device, Tensor};

use super::config::LabelSource;
use crate::control::DiscreteAction;
use crate::dataset::Dataset;
use crate::policy::latentpilot::model::{action_index, NO_PREVIOUS_ACTION};
use crate::policy::latentpilot::{LatentPilotNet, LatentPilotResult, Past, Tokenizer};
use crate::rng::Rng;

/// A dataset ready for batches: token ids per episode, the label of every row.
#[derive(Debug)]
pub struct TrainingSet {
    /// The decisions.
    pub data: Dataset,
    /// Instruction token ids per episode (in `data.episodes` order).
    pub tokens: Vec<Vec<u32>>,
    /// Training label per row (VLN-CE action code).
    pub labels: Vec<u8>,
    /// Token ids that swap in a mirrored window ("left" and "right", where the vocabulary has both).
    mirror_words: Option<(u32, u32)>,
}

/// One window: `len` decisions of episode `episode` from decision `start`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Window {
    /// Episode index in the dataset.
    pub episode: usize,
    /// First decision.
    pub start: usize,
    /// Decisions.
    pub len: usize,
    /// Mirrored left to right (see the module note).
    pub mirrored: bool,
    /// Its decisions' action history beyond the previous action reads "none yet" (training augmentation: a
    /// network that can copy its own recent actions learns to lean on them instead of on the frame).
    pub history_dropped: bool,
    /// Its frames are read `(dx, dy)` pixels off: the output pixel (x, y) is the frame's (x + dx, y + dy),
    /// clamped to the image (after mirroring, if mirrored). (0, 0) leaves them as recorded.
    pub shift: (i32, i32),
}

/// A window and the stream it belongs to (see [`TrainingSet::stream_batches`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StreamWindow {
    /// Stream index: the window's episode continues in this stream's next window.
    pub stream: usize,
    /// The window.
    pub window: Window,
}

/// The tensors of one batch.
#[derive(Debug)]
pub struct Batch {
    /// Every frame the batch needs, [M, 3, S, S].
    pub frames: Tensor,
    /// Instruction tokens per decision, [B, L].
    pub tokens: Tensor,
    /// Frame of each decision (into `frames`), [B].
    pub own_frame: Tensor,
    /// Pilot slot source of each decision: a frame index (its next frame, or its own at an episode's last
    /// decision) or M for the placeholder z_0 (an episode's first decision, and every decision without Pilot
    /// feedback), [B].
    pub slot_source: Tensor,
    /// Pilot target frame of each decision (two ahead; 0 where there is none), [B].
    pub target_frame: Tensor,
    /// 1 where the decision has a target two frames ahead, else 0, [B].
    pub target_mask: Tensor,
    /// Labels, [B] u32.
    pub labels: Tensor,
    /// Loss weight of each decision's label, [B].
    pub weights: Tensor,
    /// The executed actions before each decision, most recent first ([`NO_PREVIOUS_ACTION`] before its
    /// episode's start), and its decision index.
    pub past: Past,
}

impl TrainingSet {
    /// `data` with `tokenizer`'s ids and labels from `source`.
    pub fn new(data: Dataset, tokenizer: &Tokenizer, source: LabelSource) -> TrainingSet {
        let labels = match source {
            LabelSource::Expert => data.expert.clone(),
            LabelSource::Executed => data.executed.clone(),
        };
        TrainingSet::with_labels(data, tokenizer, labels)
    }

    /// `data` with `tokenizer`'s ids and one label per row (an aggregated buffer whose parts take their labels
    /// from different columns).
    pub fn with_labels(data: Dataset, tokenizer: &Tokenizer, labels: Vec<u8>) -> TrainingSet {
        let tokens = data
            .episodes
            .iter()
            .map(|e| tokenizer.encode(&e.instruction))
            .collect();
        let mirror_words = tokenizer.id("left").zip(tokenizer.id("right"));
        TrainingSet {
            data,
            tokens,
            labels,
            mirror_words,
        }
    }

    /// Decisions in all.
    pub fn rows(&self) -> usize {
        self.data.rows()
    }

    /// Every episode cut into windows of `window` decisions, in a seeded random order.
    pub fn windows(&self, window: usize, rng: Option<&mut Rng>) -> Vec<Window> {
        let mut all: Vec<Window> = self
            .data
            .episodes
            .iter()
            .enumerate()
            .flat_map(|(episode, entry)| {
                (0..entry.decisions)
                    .step_by(window.max(1))
                    .map(move |start| Window {
                        episode,
                        start,
                        len: window.min(entry.decisions - start),
                        mirrored: false,
                        history_dropped: false,
                        shift: (0, 0),
                    })
            })
            .collect();
        if let Some(rng) = rng {
            rng.shuffle(&mut all);
        }
        all
    }

    /// The windows of every episode in `streams` streams, for training the slot on the model's own z_{t−1}: the
    /// episodes (in a seeded random order, or in file order without `rng`) are dealt to the stream with the
    /// fewest windows so far, each stream runs its episodes' windows in order, and batch i holds the i-th window
    /// of every stream that has one, in stream order. So a window's predecessor in its episode is in the
    /// previous batch, at the same stream.
    pub fn stream_batches(
        &self,
        window: usize,
        streams: usize,
        rng: Option<&mut Rng>,
    ) -> Vec<Vec<StreamWindow>> {
        let windows = self.windows(window, None);
        let mut by_episode: Vec<Vec<Window>> = vec![Vec::new(); self.data.episodes.len()];
        for w in windows {
            by_episode[w.episode].push(w);
        }
        let mut order: Vec<usize> = (0..by_episode.len()).collect();
        if let Some(rng) = rng {
            rng.shuffle(&mut order);
        }
        let mut lanes: Vec<Vec<Window>> = vec![Vec::new(); streams.max(1)];
        for episode in order {
            if let Some(lane) = lanes.iter_mut().min_by_key(|lane| lane.len()) {
                lane.extend_from_slice(&by_episode[episode]);
            }
        }
        let depth = lanes.iter().map(Vec::len).max().unwrap_or(0);
        (0..depth)
            .map(|i| {
                lanes
                    .iter()
                    .enumerate()
                    .filter_map(|(stream, lane)| {
                        lane.get(i).map(|&window| StreamWindow { stream, window })
                    })
                    .collect()
            })
            .collect()
    }

    /// The tensors of `windows`, STOP labels weighted `stop_weight`.
    pub fn batch(
        &self,
        net: &LatentPilotNet,
        windows: &[Window],
        stop_weight: f32,
    ) -> LatentPilotResult<Batch> {
        let mut frame_rows: Vec<usize> = Vec::new();
        let mut own = Vec::new();
        let mut slot = Vec::new();
        let mut target = Vec::new();
        let mut mask = Vec::new();
        let mut labels = Vec::new();
        let mut weights = Vec::new();
        let columns = net.config().past_actions();
        let feedback = net.config().pilot_feedback;
        let mut past_actions = Vec::new();
        let mut steps = Vec::new();
        let mut tokens: Vec<u32> = Vec::new();
        // How each frame is read: mirrored, and its shift.
        let mut frame_views: Vec<(bool, (i32, i32))> = Vec::new();
        // The placeholder's index is M, known only at the end: marked here, filled below.
        const PLACEHOLDER: u32 = u32::MAX;
        for w in windows {
            let entry = &self.data.episodes[w.episode];
            let frames_end = (w.start + w.len + 2).min(entry.decisions);
            let base = frame_rows.len() as u32;
            frame_rows.extend((w.start..frames_end).map(|t| entry.first_row + t));
            for t in w.start..w.start + w.len {
                let local = (t - w.start) as u32;
                let row = entry.first_row + t;
                own.push(base + local);
                slot.push(if !feedback || self.data.step[row] == 0 {
                    PLACEHOLDER
                } else if t + 1 < entry.decisions {
                    base + local + 1
                } else {
                    base + local
                });
                let has_target = t + 2 < entry.decisions;
                target.push(if has_target { base + local + 2 } else { 0 });
                mask.push(if has_target { 1f32 } else { 0.0 });
                let label = self.labels[row];
                labels.push(mirror_action(u32::from(label), w.mirrored));
                weights.push(if label == 0 { stop_weight } else { 1.0 });
                let step = self.data.step[row] as usize;
                steps.push(step);
                past_actions.extend((1..=columns).map(|back| {
                    if back > step || back > row || (w.history_dropped && back > 1) {
                        NO_PREVIOUS_ACTION
                    } else {
                        mirror_action(u32::from(self.data.executed[row - back]), w.mirrored)
                    }
                }));
                let words = &self.tokens[w.episode];
                match (w.mirrored, self.mirror_words) {
                    (true, Some(pair)) => tokens.extend(words.iter().map(|&t| swapped(t, pair))),
                    _ => tokens.extend_from_slice(words),
                }
            }
            frame_views.extend(std::iter::repeat_n(
                (w.mirrored, w.shift),
                frames_end - w.start,
            ));
        }
        let m = frame_rows.len() as u32;
        for s in &mut slot {
            if *s == PLACEHOLDER {
                *s = m;
            }
        }
        let width = self.data.image_size as usize;
        let side = width * width * 3;
        let mut rgb = Vec::with_capacity(frame_rows.len() * side);
        let reads_depth = net.config().depth;
        let mut depth = Vec::with_capacity(if reads_depth {
            frame_rows.len() * width * width
        } else {
            0
        });
        for (&row, &(mirrored, shift)) in frame_rows.iter().zip(&frame_views) {
            view_into(self.data.frame(row), width, 3, mirrored, shift, &mut rgb);
            if reads_depth {
                view_into(
                    self.data.frame_depth(row),
                    width,
                    1,
                    mirrored,
                    shift,
                    &mut depth,
                );
            }
        }
        let b = own.len();
        let cpu = &Device::Cpu;
        Ok(Batch {
            frames: net.frames_tensor(
                &rgb,
                reads_depth.then_some(depth.as_slice()),
                frame_rows.len(),
            )?,
            tokens: net.tokens_tensor(&tokens, b)?,
            own_frame: Tensor::from_vec(own, b, cpu)?,
            slot_source: Tensor::from_vec(slot, b, cpu)?,
            target_frame: Tensor::from_vec(target, b, cpu)?,
            target_mask: Tensor::from_vec(mask, b, cpu)?,
            labels: Tensor::from_vec(labels, b, cpu)?,
            weights: Tensor::from_vec(weights, b, cpu)?,
            past: Past::new(net.config(), past_actions, &steps)?,
        })
    }
}

/// Appends `image` (`width`² pixels of `channels` bytes, rows top to bottom) to `out` as a window reads it:
/// flipped left to right if `mirrored`, then each output pixel (x, y) taken from (x + dx, y + dy), clamped to the
/// image.
fn view_into(
    image: &[u8],
    width: usize,
    channels: usize,
    mirrored: bool,
    (dx, dy): (i32, i32),
    out: &mut Vec<u8>,
) {
    let line = width * channels;
    // A frame of another size is passed on as it is, for the tensor's size check to name.
    if (!mirrored && (dx, dy) == (0, 0)) || image.len() != width * line {
        out.extend_from_slice(image);
        return;
    }
    let last = width.saturating_sub(1) as i32;
    let clamp = |v: i32| v.clamp(0, last) as usize;
    for y in 0..width as i32 {
        let source = &image[clamp(y + dy) * line..][..line];
        for x in 0..width as i32 {
            let column = clamp(x + dx);
            let column = if mirrored {
                last as usize - column
            } else {
                column
            };
            out.extend_from_slice(&source[column * channels..][..channels]);
        }
    }
}

/// `code` (a VLN-CE action) in the mirror image: TURN_LEFT and TURN_RIGHT swap.
fn mirror_action(code: u32, mirrored: bool) -> u32 {
    let turns = (
        action_index(DiscreteAction::TurnLeft),
        action_index(DiscreteAction::TurnRight),
    );
    if mirrored {
        swapped(code, turns)
    } else {
        code
    }
}

/// `value` with the two members of `pair` exchanged (anything else unchanged).
fn swapped(value: u32, (a, b): (u32, u32)) -> u32 {
    if value == a {
        b
    } else if value == b {
        a
    } else {
        value
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::shard::synthetic;
    use crate::policy::latentpilot::{vocabulary, ModelConfig};

    fn net_for(data: &Dataset) -> (LatentPilotNet, Tokenizer) {
        net_with_feedback(data, true)
    }

    fn net_with_feedback(data: &Dataset, pilot_feedback: bool) -> (LatentPilotNet, Tokenizer) {
        let texts: Vec<String> = data
            .episodes
            .iter()
            .map(|e| e.instruction.clone())
            .collect();
        let config = ModelConfig {
            image_size: data.image_size,
            d_model: 16,
            heads: 2,
            conv_channels: [4, 4, 8],
            max_instruction_tokens: 12,
            step_buckets: 3,
            action_history: 2,
            pilot_feedback,
            ..ModelConfig::with_vocab(vocabulary(&texts))
        };
        let tokenizer = Tokenizer::new(&config.vocab, 12);
        (LatentPilotNet::new(config, 1).expect("net"), tokenizer)
    }

    #[test]
    fn each_decision_gets_its_frame_the_next_as_slot_and_the_one_after_as_target() {
        // One episode of 5 decisions in windows of 3: [0, 1, 2] and [3, 4].
        let data = synthetic(1, 5, 16, 2);
        let (net, tokenizer) = net_for(&data);
        let set = TrainingSet::new(data, &tokenizer, LabelSource::Expert);
        let windows = set.windows(3, None);
        assert_eq!(
            windows,
            [
                Window {
                    episode: 0,
                    start: 0,
                    len: 3,
                    mirrored: false,
                    history_dropped: false,
                    shift: (0, 0),
                },
                Window {
                    episode: 0,
                    start: 3,
                    len: 2,
                    mirrored: false,
                    history_dropped: false,
                    shift: (0, 0),
                }
            ]
        );
        let batch = set.batch(&net, &windows, 4.0).expect("batch");
        // Frames: window 1 holds decisions 0..5 (its 3 + 2 ahead), window 2 holds 3..5: M = 7.
        assert_eq!(batch.frames.dims()[0], 7);
        let v = |t: &Tensor| t.to_vec1::<u32>().expect("u32");
        assert_eq!(v(&batch.own_frame), [0, 1, 2, 5, 6]);
        // Decision 0 reads the placeholder (index M = 7); decision 4, the last, its own frame.
        assert_eq!(v(&batch.slot_source), [7, 2, 3, 6, 6]);
        assert_eq!(v(&batch.target_frame), [2, 3, 4, 0, 0]);
        assert_eq!(
            batch.target_mask.to_vec1::<f32>().expect("mask"),
            [1.0, 1.0, 1.0, 0.0, 0.0]
        );
        // Each decision reads the two actions executed before it, most recent first ("none yet" before the
        // episode's start), and its decision index capped at the last of 3 buckets.
        let e: Vec<u32> = set.data.executed.iter().map(|&a| u32::from(a)).collect();
        let none = NO_PREVIOUS_ACTION;
        assert_eq!(
            batch.past.actions.to_vec2::<u32>().expect("past"),
            [
                [none, none],
                [e[0], none],
                [e[1], e[0]],
                [e[2], e[1]],
                [e[3], e[2]]
            ]
        );
        assert_eq!(v(&batch.past.steps), [0, 1, 2, 2, 2]);
        // A window whose history is dropped keeps only the previous action.
        let dropped: Vec<Window> = windows
            .iter()
            .map(|w| Window {
                history_dropped: true,
                ..*w
            })
            .collect();
        let batch = set.batch(&net, &dropped, 4.0).expect("batch");
        assert_eq!(
            batch.past.actions.to_vec2::<u32>().expect("past"),
            [
                [none, none],
                [e[0], none],
                [e[1], none],
                [e[2], none],
                [e[3], none]
            ]
        );
        // The last decision is the STOP, weighted.
        assert_eq!(v(&batch.labels)[4], 0);
        assert_eq!(batch.weights.to_vec1::<f32>().expect("w")[4], 4.0);
    }

    #[test]
    fn without_pilot_feedback_every_slot_reads_the_placeholder() {
        // The same episode and windows as above: only the slot changes, every decision reads z_0 (index M = 7).
        let data = synthetic(1, 5, 16, 2);
        let (net, tokenizer) = net_with_feedback(&data, false);
        let set = TrainingSet::new(data, &tokenizer, LabelSource::Expert);
        let batch = set.batch(&net, &set.windows(3, None), 4.0).expect("batch");
        let v = |t: &Tensor| t.to_vec1::<u32>().expect("u32");
        assert_eq!(v(&batch.slot_source), [7, 7, 7, 7, 7]);
        assert_eq!(v(&batch.own_frame), [0, 1, 2, 5, 6]);
        assert_eq!(v(&batch.target_frame), [2, 3, 4, 0, 0]);
    }

    #[test]
    fn stream_batches_run_each_episode_in_order_on_one_stream() {
        // Four episodes of 7, 3, 5 and 9 decisions in windows of 3, on 2 streams.
        let mut data = synthetic(4, 9, 16, 4);
        for (entry, decisions) in data.episodes.iter_mut().zip([7, 3, 5, 9]) {
            entry.decisions = decisions;
        }
        let (_, tokenizer) = net_for(&data);
        let set = TrainingSet::new(data, &tokenizer, LabelSource::Expert);
        let mut rng = Rng::from_seed(3);
        let batches = set.stream_batches(3, 2, Some(&mut rng));
        // Every window exactly once.
        let mut all: Vec<Window> = batches.iter().flatten().map(|w| w.window).collect();
        all.sort_by_key(|w| (w.episode, w.start));
        assert_eq!(all, set.windows(3, None));
        for (i, batch) in batches.iter().enumerate() {
            // At most one window per stream, in stream order.
            let streams: Vec<usize> = batch.iter().map(|w| w.stream).collect();
            assert!(streams.windows(2).all(|p| p[0] < p[1]), "{streams:?}");
            // A window that does not start its episode follows its predecessor on the same stream.
            for w in batch.iter().filter(|w| w.window.start > 0) {
                let before = i
                    .checked_sub(1)
                    .and_then(|j| batches[j].iter().find(|p| p.stream == w.stream))
                    .expect("a predecessor");
                assert_eq!(before.window.episode, w.window.episode);
                assert_eq!(before.window.start + before.window.len, w.window.start);
            }
        }
        // Without a generator the episodes are dealt in file order: 0 and 3 on stream 0, 1 and 2 on stream 1.
        let fixed = set.stream_batches(3, 2, None);
        let lane = |stream: usize| -> Vec<(usize, usize)> {
            fixed
                .iter()
                .flatten()
                .filter(|w| w.stream == stream)
                .map(|w| (w.window.episode, w.window.start))
                .collect()
        };
        assert_eq!(lane(0), [(0, 0), (0, 3), (0, 6), (3, 0), (3, 3), (3, 6)]);
        assert_eq!(lane(1), [(1, 0), (2, 0), (2, 3)]);
    }

    #[test]
    fn labels_come_from_the_expert_or_the_executed_column() {
        let mut data = synthetic(1, 4, 16, 3);
        data.executed = vec![2, 2, 2, 2];
        let (_, tokenizer) = net_for(&data);
        let expert = TrainingSet::new(data.clone(), &tokenizer, LabelSource::Expert);
        let executed = TrainingSet::new(data.clone(), &tokenizer, LabelSource::Executed);
        assert_eq!(expert.labels, data.expert);
        assert_eq!(executed.labels, [2, 2, 2, 2]);
    }

    #[test]
    fn a_mirrored_window_flips_its_frames_swaps_its_turns_and_its_left_and_right() {
        let mut data = synthetic(1, 4, 16, 5);
        data.episodes[0].instruction = "turn left then right and stop".into();
        data.expert = vec![2, 3, 1, 0];
        data.executed = data.expert.clone();
        let (net, tokenizer) = net_for(&data);
        let set = TrainingSet::new(data, &tokenizer, LabelSource::Expert);
        let plain = set.windows(4, None);
        let mirrored: Vec<Window> = plain
            .iter()
            .map(|w| Window {
                mirrored: true,
                ..*w
            })
            .collect();
        let a = set.batch(&net, &plain, 4.0).expect("plain");
        let b = set.batch(&net, &mirrored, 4.0).expect("mirrored");
        let v = |t: &Tensor| t.to_vec1::<u32>().expect("u32");
        assert_eq!(v(&a.labels), [2, 3, 1, 0]);
        assert_eq!(v(&b.labels), [3, 2, 1, 0]);
        let none = NO_PREVIOUS_ACTION;
        assert_eq!(
            b.past.actions.to_vec2::<u32>().expect("past"),
            [[none, none], [3, none], [2, 3], [1, 2]]
        );
        // The words swap, and nothing else in the instruction does.
        let (left, right) = (
            tokenizer.id("left").expect("left"),
            tokenizer.id("right").expect("right"),
        );
        let words_a = a.tokens.get(0).expect("row").to_vec1::<u32>().expect("ids");
        let words_b = b.tokens.get(0).expect("row").to_vec1::<u32>().expect("ids");
        let swapped: Vec<u32> = words_a
            .iter()
            .map(|&t| {
                if t == left {
                    right
                } else if t == right {
                    left
                } else {
                    t
                }
            })
            .collect();
        assert_eq!(words_b, swapped);
        assert_ne!(words_a, words_b);
        // Each frame is its own image read right to left.
        let reversed = Tensor::from_vec((0..16u32).rev().collect::<Vec<u32>>(), 16, &Device::Cpu)
            .expect("indices");
        let flipped = a.frames.index_select(&reversed, 3).expect("flip");
        let diff = (flipped - &b.frames)
            .expect("diff")
            .abs()
            .expect("abs")
            .sum_all()
            .expect("sum")
            .to_scalar::<f32>()
            .expect("scalar");
        assert_eq!(diff, 0.0);
    }
}
