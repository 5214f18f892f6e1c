"""The speaker (altr.speaker): decoder shapes and masking, greedy decoding against the argmax
and the teacher-forced log-probability, beam search against greedy and against exhaustive
search, the BLEU wiring, the nearest-train-instruction baseline on a hand case, the
augmentation sampler, bit-exact resume, a falling training loss, and the command line's
outputs and error paths. Everything runs on the smoke world with tiny models."""

from __future__ import annotations

import itertools
import json
import math
import re

import numpy as np
import pytest
import torch
from support.pinned import assert_pinned

from altr.data import DataDir, view_orientations
from altr.data.records import Instruction, load_split_file
from altr.speaker.__main__ import main
from altr.speaker.augment import sample_paths, taken_pairs
from altr.speaker.baseline import NearestTrainInstruction, turn_angles
from altr.speaker.batches import path_batch, target_ids
from altr.speaker.bleu import corpus_bleu4
from altr.speaker.config import SpeakerConfig
from altr.speaker.decode import beam_search, greedy_decode
from altr.speaker.inference import open_inputs
from altr.speaker.losses import sequence_log_probs, token_log_probs
from altr.speaker.model import Speaker, SpeakerModelConfig
from altr.speaker.trainer import SpeakerTask, train
from altr.training import TrainingStopped, read_checkpoint

PAD, UNK, EOS = 0, 1, 2


@pytest.fixture(scope="module")
def smoke(smoke_data_dir):
    data = DataDir(smoke_data_dir)
    cfg = SpeakerConfig.preset("smoke", data_dir=str(smoke_data_dir))
    train_split = data.split("train")
    inputs = open_inputs(data, cfg, data.vocab(), sorted({r.scan for r in train_split}))
    return data, inputs


def tiny_speaker(vocab_size: int, feature_dim: int, seed: int = 0, hidden: int = 16) -> Speaker:
    cfg = SpeakerModelConfig(vocab_size=vocab_size, feature_dim=feature_dim, embed_dim=8, hidden=hidden, encoder_layers=1,
                             attn_dim=8, dropout=0.0)
    return Speaker(cfg, view_orientations(), generator=torch.Generator().manual_seed(seed)).eval()


def smoke_cfg(smoke_data_dir, out, **overrides) -> SpeakerConfig:
    overrides.setdefault("val_splits", ("val_unseen",))
    return SpeakerConfig.preset("smoke", data_dir=str(smoke_data_dir), out_dir=str(out), progress=False, **overrides)


TINY = dict(steps=6, checkpoint_every=3, log_every=3, batch_size=4, val_max_paths=4, max_train_instructions=24,
            max_decode_len=12)


@pytest.fixture(scope="module")
def tiny_run(smoke_data_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("speaker") / "run"
    train(smoke_cfg(smoke_data_dir, out, **TINY))
    return out


def test_the_tiny_run_trains_as_pinned(tiny_run):
    assert_pinned("speaker", tiny_run)


# ---------------------------------------------------------------------------- model
def test_shapes_masking_and_batch_independence(smoke):
    data, inputs = smoke
    records = sorted(data.split("train"), key=lambda r: len(r.path))
    short, long = records[0], records[-1]
    assert len(short.path) < len(long.path)
    model = tiny_speaker(len(inputs.vocab), inputs.table.dim)
    batch = path_batch([short, long], inputs.table, inputs.geometry)
    targets = target_ids(inputs.vocab, [short.instructions[0], long.instructions[0]], 80)
    logits = model(*batch.inputs(), targets)
    assert logits.shape == (*targets.shape, len(inputs.vocab))
    assert torch.isinf(logits[..., PAD]).all() and torch.isfinite(logits[..., 3:]).all()
    enc = model.encode(*batch.inputs())
    assert enc.context.shape == (2, len(long.path), 16)
    assert (enc.context[0, len(short.path):] == 0).all()
    alone = model.encode(*path_batch([short], inputs.table, inputs.geometry).inputs())
    torch.testing.assert_close(alone.context[0], enc.context[0, : len(short.path)])
    torch.testing.assert_close(alone.h[0], enc.h[0])
    # The move input of the last step is STOP, the others a move (4th entry 0).
    assert batch.moves[0, len(short.path) - 1].tolist() == [0, 0, 0, 1]
    assert (batch.moves[0, : len(short.path) - 1, 3] == 0).all()


def test_teacher_forcing_logits_match_stepwise_decoding(smoke):
    data, inputs = smoke
    record = data.split("train")[0]
    model = tiny_speaker(len(inputs.vocab), inputs.table.dim)
    batch = path_batch([record], inputs.table, inputs.geometry)
    targets = target_ids(inputs.vocab, [record.instructions[0]], 80)
    logits = model(*batch.inputs(), targets)
    enc = model.encode(*batch.inputs())
    state, previous = model.initial_state(enc), None
    for i in range(targets.shape[1]):
        step_logits, state = model.step(previous, state, enc)
        torch.testing.assert_close(step_logits, logits[:, i])
        previous = targets[:, i]


def _model_with_ending(smoke):
    """A random tiny speaker whose <EOS> bias is bisected until greedy decoding ends some of 12
    paths and cuts the others at 10 words, so both endings are exercised. (The switch from
    "none end" to "all end" is within a few hundredths of bias for a random model, so no fixed
    bias survives a change of initialisation.)"""
    data, inputs = smoke
    records = data.split("train")[:12]
    batch = path_batch(records, inputs.table, inputs.geometry)
    model = tiny_speaker(len(inputs.vocab), inputs.table.dim, seed=3)
    base = model.out.bias[EOS].item()
    low, high = -2.0, 4.0  # no path ends / every path ends at its first word
    for _ in range(40):
        middle = (low + high) / 2
        with torch.no_grad():
            model.out.bias[EOS] = base + middle
        ended = greedy_decode(model, model.encode(*batch.inputs()), max_len=10).ended
        if any(ended) and not all(ended):
            return model, records, batch
        low, high = (low, middle) if all(ended) else (middle, high)
    raise AssertionError("no <EOS> bias gives mixed endings")


def test_greedy_is_the_argmax_and_its_log_prob_the_sum_of_step_log_probs(smoke):
    model, records, batch = _model_with_ending(smoke)
    enc = model.encode(*batch.inputs())
    decoded = greedy_decode(model, enc, max_len=10)
    assert any(decoded.ended) and not all(decoded.ended)  # both endings are checked
    for b, (words, ended) in enumerate(zip(decoded.tokens, decoded.ended, strict=True)):
        ids = words + ([EOS] if ended else [])
        assert (ended or len(words) == 10) and EOS not in words and UNK not in words
        one = path_batch([records[b]], smoke[1].table, smoke[1].geometry)
        logits = model(*one.inputs(), torch.tensor([ids]))
        allowed = torch.log_softmax(logits[0], -1).clone()
        allowed[:, [PAD, UNK]] = -math.inf
        allowed[0, EOS] = -math.inf  # no empty instruction
        assert allowed.argmax(-1).tolist() == ids
        expected = sequence_log_probs(logits, torch.tensor([ids]))[0]
        assert decoded.log_prob[b].item() == pytest.approx(expected.item(), abs=1e-4)
        steps = token_log_probs(logits, torch.tensor([ids]))[0]
        assert decoded.log_prob[b].item() == pytest.approx(float(steps.detach().double().sum()), abs=1e-4)


def test_beam_of_one_is_greedy(smoke):
    model, _, batch = _model_with_ending(smoke)
    enc = model.encode(*batch.inputs())
    greedy = greedy_decode(model, enc, max_len=10)
    beam = beam_search(model, enc, 1, max_len=10)
    assert beam.tokens == greedy.tokens and beam.ended == greedy.ended
    torch.testing.assert_close(beam.log_prob, greedy.log_prob)


def test_wide_beam_finds_the_exhaustive_optimum(smoke):
    """A 6-word vocabulary (3 choosable words and <EOS>) and 4 ids at most: a beam of 108 (every
    one-word extension of the 27 longest live prefixes) is exhaustive search."""
    data, inputs = smoke
    cfg = SpeakerModelConfig(vocab_size=6, feature_dim=inputs.table.dim, embed_dim=8, hidden=16, encoder_layers=1, attn_dim=8,
                             dropout=0.0)
    model = Speaker(cfg, view_orientations(), generator=torch.Generator().manual_seed(5)).eval()
    with torch.no_grad():
        model.out.bias[EOS] += 0.5
        model.out.weight.mul_(8.0)  # peaked distributions, so the search matters
    records = data.split("train")[:4]
    batch = path_batch(records, inputs.table, inputs.geometry)
    enc = model.encode(*batch.inputs())
    max_len = 4
    best = beam_search(model, enc, 108, max_len=max_len)
    greedy = greedy_decode(model, enc, max_len=max_len)
    for b in range(len(records)):
        one = path_batch([records[b]], inputs.table, inputs.geometry)
        scored = []
        for n in range(1, max_len + 1):  # every sequence: n words then <EOS> (n < max_len), or cut at max_len
            for words in itertools.product([3, 4, 5], repeat=n):
                ids = list(words) + ([EOS] if n < max_len else [])
                logits = model(*one.inputs(), torch.tensor([ids]))
                score = float(sequence_log_probs(logits, torch.tensor([ids]))[0].detach())
                scored.append((score, list(words), n < max_len))
        top = max(scored, key=lambda s: s[0])
        assert best.tokens[b] == top[1] and best.ended[b] == top[2]
        assert best.log_prob[b].item() == pytest.approx(top[0], abs=1e-4)
        assert best.log_prob[b] >= greedy.log_prob[b] - 1e-6


# ---------------------------------------------------------------------------- BLEU and baseline
def test_bleu_of_references_is_100_and_of_garbage_about_0():
    refs = [["Walk past the sofa and turn left.", "Go by the couch, then left.", "Turn left after the sofa."],
            ["Go up the stairs and stop at the top.", "Climb the stairs; wait at the landing."],
            ["Exit the bedroom and wait in the hall.", "Leave the bedroom. Stop in the hallway.",
             "Walk out of the bedroom into the hall.", "Out of the bedroom, stop in the hallway."]]
    assert corpus_bleu4([r[0] for r in refs], refs) == pytest.approx(100.0)
    assert corpus_bleu4([r[-1] for r in refs], refs) == pytest.approx(100.0)  # any reference, variable counts
    assert corpus_bleu4([["zebra", "quantum", "xylophone", "nebula", "kiwi"]] * 3, refs) < 1.0
    partial = corpus_bleu4(["walk past the sofa and turn right .", "go up the stairs", "exit the bedroom"], refs)
    assert 1.0 < partial < 100.0
    with pytest.raises(ValueError, match="2 hypotheses but 3"):
        corpus_bleu4(["a", "b"], refs)


def test_bleu_is_corpus_level_over_all_references():
    """n-gram counts are pooled over the corpus before the geometric mean, not averaged per
    sentence: path 1 matches exactly, path 2 misses its last word (6 tokens each), so the
    precisions are 11/12, 9/10, 7/8, 5/6 and the brevity penalty 1; a per-sentence mean would
    be (100 + 100 (5/6 4/5 3/4 2/3)^(1/4)) / 2 = 87.99."""
    refs = [["x y z u v w", "a b c d e f"], ["p q r s t o", "g h i j k l", "m n o p q r"]]
    expected = 100 * (11 / 12 * 9 / 10 * 7 / 8 * 5 / 6) ** 0.25
    assert corpus_bleu4(["a b c d e f", "g h i j k zz"], refs) == pytest.approx(expected, abs=1e-9)


class HandGeometry:
    """Turn sequences given directly: path ["t:<deg>,<deg>,..."] (one viewpoint per move + 1)."""

    @staticmethod
    def _turns(path):
        return [math.radians(float(x)) for x in path[0][2:].split(",")] if path[0].startswith("t:") else []

    def moves(self, scan, path):
        headings, heading = [], 0.0
        for turn in self._turns(path):
            heading += turn
            headings.append((heading, 0.0))
        return headings

    def arrival_headings(self, scan, path, start_heading):
        return np.array([start_heading, *(h for h, _ in self.moves(scan, path))])


def hand_instruction(instr_id: str, turns: list[float]) -> Instruction:
    path_id = int(instr_id.split("_")[0])
    path = ["t:" + ",".join(str(t) for t in turns)] + [f"v{i}" for i in range(len(turns))]
    return Instruction(instr_id, path_id, "scan", path, 0.0, f"text of {instr_id}")


def test_nearest_train_instruction_on_a_hand_case():
    train = [hand_instruction("9_2", [0, 90, 0]), hand_instruction("10_0", [0, 90, 0]),
             hand_instruction("9_1", [0, 90, 0]), hand_instruction("3_0", [0, -90, 0]),
             hand_instruction("4_0", [0, 90, 0, 0]), hand_instruction("5_0", [170, 0]),
             hand_instruction("6_0", [0, 0]), hand_instruction("7_0", [0, 90, 0, 10, 90, 0])]
    baseline = NearestTrainInstruction(train, HandGeometry())  # type: ignore[arg-type]

    def query(turns):
        return hand_instruction("0_0", turns)

    geometry = HandGeometry()
    np.testing.assert_allclose(turn_angles(geometry, query([10, 350, -170])),  # type: ignore[arg-type]
                               np.radians([10, -10, -170]))
    # Same number of moves first: [0, 90, 0, 0] matches exactly but has 4 moves.
    assert baseline.pick(query([0, 80, 0])).instr_id == "9_1"  # the tie 9_1 / 9_2 / 10_0: smallest numeric id
    assert baseline.pick(query([0, -100, 10])).instr_id == "3_0"
    assert baseline.pick(query([0, 90, 0, 5])).instr_id == "4_0"
    assert baseline.pick(query([-170, 0])).instr_id == "5_0"  # 170 and -170 are 20 degrees apart, not 340
    # No train path has 5 moves: the nearest count, 4 before 6 (7_0 would match exactly), compared
    # on the common first moves.
    assert baseline.pick(query([0, 90, 0, 10, 90])).instr_id == "4_0"


def test_baseline_picks_the_train_path_itself_on_the_smoke_world(smoke):
    data, inputs = smoke
    train_instr = data.instructions("train")
    baseline = NearestTrainInstruction(train_instr, inputs.geometry)
    for instruction in train_instr[::45]:
        picked = baseline.pick(instruction)
        assert picked.path_id == instruction.path_id and picked.instr_id.endswith("_0")


# ---------------------------------------------------------------------------- augmentation
def test_augment_sampler_paths(smoke):
    data, _ = smoke
    world, train_split = data.world, data.split("train")
    scans = sorted({r.scan for r in train_split})
    taken = taken_pairs(train_split)
    paths = sample_paths(world, scans, taken, 40, seed=7)
    assert len(paths) == 40
    train_paths = {(r.scan, tuple(r.path)) for r in train_split}
    for p in paths:
        assert p.scan in scans and 4 <= len(p.path) - 1 <= 6
        assert p.distance >= 5.0 and world.path_length(p.scan, p.path) == pytest.approx(p.distance)
        assert world.shortest_path(p.scan, p.path[0], p.path[-1]) == p.path
        assert (p.scan, tuple(p.path)) not in train_paths
        assert (p.scan, p.path[0], p.path[-1]) not in taken and (p.scan, p.path[-1], p.path[0]) not in taken
        assert 0.0 <= p.heading < 2 * math.pi
    assert len({(p.scan, p.path[0], p.path[-1]) for p in paths}) == 40
    assert sample_paths(world, scans, taken, 40, seed=7) == paths
    assert sample_paths(world, scans, taken, 40, seed=8) != paths
    with pytest.raises(ValueError, match="only 0 qualifying paths exist"):
        sample_paths(world, scans, taken, 5, seed=0, min_edges=40, max_edges=40)


def test_augment_sampler_is_uniform_without_repeats_and_says_how_many_qualify(smoke):
    """Asking for too many names the number K of qualifying pairs; asking for K gives each once,
    whatever the seed; a first pair of 1 out of K shows up about 1/K of the time."""
    data, _ = smoke
    world, train_split = data.world, data.split("train")
    scans = sorted({r.scan for r in train_split})[:1]
    taken = taken_pairs(train_split)
    with pytest.raises(ValueError, match=r"only (\d+) qualifying") as info:
        sample_paths(world, scans, taken, 10**9, seed=0)
    k = int(re.search(r"only (\d+)", str(info.value)).group(1))  # type: ignore[union-attr]
    assert 10 < k < 10**9
    every = {tuple(p.path) for p in sample_paths(world, scans, taken, k, seed=1)}
    assert len(every) == k and every == {tuple(p.path) for p in sample_paths(world, scans, taken, k, seed=2)}
    firsts = [tuple(sample_paths(world, scans, taken, 1, seed=s)[0].path) for s in range(300)]
    assert all(f in every for f in firsts) and len(set(firsts)) > min(k, 300) / 3


def test_augment_command_writes_r2r_json(tiny_run, smoke_data_dir, tmp_path, capsys):
    out = tmp_path / "aug.json"
    args = ["augment", "--data-dir", str(smoke_data_dir), "--run", str(tiny_run), "--out", str(out), "--size", "6",
            "--seed", "3"]
    assert main(args) == 0
    summary = json.loads(capsys.readouterr().out)
    items = json.loads(out.read_text())
    records = load_split_file(out)  # the R2R loader accepts it
    assert summary["size"] == len(items) == len(records) == 6
    data = DataDir(smoke_data_dir)
    train_ids = {r.path_id for name in data.split_names() for r in data.split(name)}
    for item in items:
        assert set(item) == {"distance", "scan", "path_id", "path", "heading", "instructions", "speaker_logprob",
                             "speaker_tokens"}
        assert item["path_id"] not in train_ids and item["scan"] in data.scans("train")
        assert item["instructions"] == [" ".join(item["speaker_tokens"])] and item["speaker_tokens"]
        assert item["speaker_logprob"] < 0
    assert main(args[:-1] + ["4"]) == 0 and json.loads(out.read_text()) != items  # another seed, other paths
    assert main(args) == 0 and json.loads(out.read_text()) == items


# ---------------------------------------------------------------------------- training
def test_resume_is_bit_exact(smoke_data_dir, tmp_path, monkeypatch):
    whole = train(smoke_cfg(smoke_data_dir, tmp_path / "whole", **TINY))
    with pytest.raises(TrainingStopped):
        train(smoke_cfg(smoke_data_dir, tmp_path / "split", **TINY), stop_at_step=3)
    cut = read_checkpoint(tmp_path / "split", "altr-speaker/1")["step"]
    assert 0 < cut <= 3
    # Determinism would make a silent restart from scratch look the same: the resumed run
    # must train only the steps after its checkpoint.
    steps = []
    original = SpeakerTask.train_step
    monkeypatch.setattr(SpeakerTask, "train_step", lambda self: steps.append(self.step) or original(self))
    resumed = train(smoke_cfg(smoke_data_dir, tmp_path / "split", **TINY))
    assert steps == list(range(cut, TINY["steps"]))
    strip = lambda history: [{k: v for k, v in h.items() if k != "examples_per_s"} for h in history]  # noqa: E731
    assert strip(resumed.history) == strip(whole.history) and resumed.val_metrics == whole.val_metrics
    a = read_checkpoint(tmp_path / "whole", "altr-speaker/1")["model"]
    b = read_checkpoint(tmp_path / "split", "altr-speaker/1")["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert set(whole.val_metrics) == {"val_unseen/bleu4", "val_unseen/baseline_bleu4"}
    assert (tmp_path / "whole" / "scalars.csv").is_file()
    assert (tmp_path / "whole" / "generated_val_unseen.json").is_file()


def test_training_loss_goes_down(smoke_data_dir, tmp_path):
    result = train(smoke_cfg(smoke_data_dir, tmp_path / "run", steps=20, log_every=5, checkpoint_every=20,
                             batch_size=8, max_train_instructions=8, val_max_paths=2, max_decode_len=8))
    losses = [h["loss"] for h in result.history]
    assert len(losses) == 4 and losses[-1] < 0.8 * losses[0], losses


def test_glove_initialises_the_word_embeddings(tiny_run, smoke_data_dir):
    data = DataDir(smoke_data_dir)
    vocab = data.vocab()
    vectors = data.word_vectors(vocab, dim=300)[0]
    # A fresh model of the same run starts from GloVe: rebuild it the trainer's way, no steps.
    from altr.speaker.trainer import SpeakerTask
    from altr.training import Distributed

    task = SpeakerTask(smoke_cfg(smoke_data_dir, tiny_run.parent / "unused", **TINY), Distributed("cpu"))
    task.build(None)
    np.testing.assert_array_equal(task.model.embedding.weight[1:].detach().numpy(), vectors[1:])


# ---------------------------------------------------------------------------- command line
def test_evaluate_command_prints_both_scores(tiny_run, smoke_data_dir, capsys):
    assert main(["evaluate", str(tiny_run), "--split", "val_seen", "--data-dir", str(smoke_data_dir)]) == 0
    result = json.loads(capsys.readouterr().out)
    assert result["split"] == "val_seen" and result["paths"] == len(DataDir(smoke_data_dir).split("val_seen"))
    assert 0.0 <= result["bleu4"] <= 100.0 and 0.0 < result["baseline_bleu4"] <= 100.0
    assert main(["evaluate", str(tiny_run), "--split", "val_seen", "--data-dir", str(smoke_data_dir),
                 "--beam", "3"]) == 0
    assert json.loads(capsys.readouterr().out)["beam"] == 3


@pytest.mark.parametrize("argv, culprit", [
    (["train", "--scale", "smoke", "--data-dir", "{data}", "--out", "{tmp}/r", "--set", "hiden=3"], "hiden"),
    (["train", "--scale", "smoke", "--data-dir", "{data}", "--out", "{tmp}/r", "--set", "hidden=big"], "hidden"),
    (["train", "--scale", "smoke", "--data-dir", "{data}", "--out", "{tmp}/r", "--set", "val_splits=test"],
     "val_splits"),
    (["train", "--config", "{tmp}/missing.json", "--data-dir", "{data}", "--out", "{tmp}/r"], "missing.json"),
    (["evaluate", "{tmp}/no-run", "--split", "val_seen", "--data-dir", "{data}"], "no-run"),
    (["evaluate", "{run}", "--split", "val_seen", "--data-dir", "{data}", "--beam", "0"], "--beam"),
    (["augment", "--data-dir", "{data}", "--run", "{tmp}/no-run", "--out", "{tmp}/a.json", "--size", "3"], "no-run"),
    (["augment", "--data-dir", "{data}", "--run", "{run}", "--out", "{tmp}/a.json", "--size", "0"], "--size"),
    (["augment", "--data-dir", "{data}", "--run", "{run}", "--out", "{tmp}", "--size", "3"], "is a directory"),
    (["augment", "--data-dir", "{data}", "--run", "{run}", "--out", "{tmp}/a.json", "--size", "1000000"],
     "qualifying paths exist"),
])
def test_bad_input_is_a_clear_error_with_status_2(argv, culprit, tiny_run, smoke_data_dir, tmp_path, capsys):
    args = [a.format(data=smoke_data_dir, tmp=tmp_path, run=tiny_run) for a in argv]
    assert main(args) == 2
    err = capsys.readouterr().err
    assert culprit in err and "Traceback" not in err


@pytest.mark.parametrize("argv, culprit", [
    (["evaluate", "run", "--split", "test", "--data-dir", "{data}"], "--split"),
    (["evaluate", "run", "--split", "val_seen", "--data-dir", "no/such/dir"], "--data-dir"),
    (["augment", "--data-dir", "embedded:huge", "--run", "r", "--out", "a.json", "--size", "3"], "--data-dir"),
    (["train", "--scale", "huge", "--data-dir", "{data}", "--out", "r"], "--scale"),
])
def test_usage_errors_exit_with_status_2(argv, culprit, smoke_data_dir, capsys):
    with pytest.raises(SystemExit) as exit_info:
        main([a.format(data=smoke_data_dir) for a in argv])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and culprit in err and "Traceback" not in err


def test_config_errors_name_the_key(tmp_path):
    with pytest.raises(ValueError, match="unknown key.*'nope'"):
        SpeakerConfig.from_dict({"nope": 1})
    with pytest.raises(ValueError, match="unknown scale 'huge'"):
        SpeakerConfig.preset("huge")
    bad = tmp_path / "bad.json"
    bad.write_text("[1, 2]")
    with pytest.raises(ValueError, match="bad.json: a config must be a JSON object"):
        SpeakerConfig.from_json(bad)
    with pytest.raises(ValueError, match="dropout must lie in"):
        SpeakerConfig.preset("smoke", dropout=1.5)
    cfg = SpeakerConfig.preset("real")
    assert (cfg.feature_source, cfg.feature_norm) == ("sight", "global")
    assert SpeakerConfig.from_dict(cfg.to_dict()) == cfg
