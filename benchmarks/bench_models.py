"""Model benchmark: batched MRGCN training and streaming prediction, each against a baseline.

Synthetic clips (no data needed): ~15 nodes and ~40 edges per frame, 12 relations, ~20 frames
per clip, one-hot node kinds plus kinematic columns. Every figure is printed next to a baseline
measured in the same run on the same machine, as a ratio:

* training (2 threads, forward + backward + Adam, batches of 32 clips): all frames of a batch in
  one PyG batch and one packed LSTM call, against the original's loop that runs the clips of a
  step through the model one at a time (with our convolution, and with the original's default
  ``FastRGCNConv``), and against the same batched model built on PyG's ``RGCNConv``, which loops
  over the relations in Python;
* streaming (1 thread, eval): one ``StreamingPredictor.step`` per frame, against re-running the
  batch path over the clip so far at every frame, and against PyG's ``RGCNConv`` in the step.

Collating batches (the data pipeline's job) is done before the clock starts.

Run: ``.venv/bin/python benchmarks/bench_models.py`` (about half a minute; ``--quick`` for a
smaller dataset).
"""

from __future__ import annotations

import argparse
import random
import statistics
import time

import torch
from torch_geometric.nn import RGCNConv

from roadscene2vec.models import MRGCN, StreamingPredictor

NUM_KINDS = 9
NUM_KINEMATIC = 6
NUM_FEATURES = NUM_KINDS + NUM_KINEMATIC
NUM_RELATIONS = 12
TARGET_TRAIN_GRAPHS_PER_S = 5000.0
TARGET_STREAM_MS = 2.0


def make_frame(gen: torch.Generator, num_nodes: int, num_edges: int):
    kinds = torch.randint(0, NUM_KINDS, (num_nodes,), generator=gen)
    x = torch.cat(
        [
            torch.nn.functional.one_hot(kinds, NUM_KINDS).float(),
            torch.randn(num_nodes, NUM_KINEMATIC, generator=gen),
        ],
        dim=1,
    )
    edge_index = torch.randint(0, num_nodes, (2, num_edges), generator=gen)
    edge_type = torch.randint(0, NUM_RELATIONS, (num_edges,), generator=gen)
    return x, edge_index, edge_type


def make_dataset(num_clips: int, seed: int = 0):
    gen = torch.Generator().manual_seed(seed)
    rng = random.Random(seed)
    clips = []
    for _ in range(num_clips):
        frames = []
        for _ in range(rng.randint(18, 22)):
            n = rng.randint(12, 18)
            frames.append(make_frame(gen, n, rng.randint(2 * n, 3 * n)))
        clips.append((frames, rng.randint(0, 1)))
    return clips


def collate(clips):
    """All frames of all clips in one batch (as the data pipeline's collate does)."""
    xs, edges, types, batch, frame_clip, frame_labels, labels = [], [], [], [], [], [], []
    offset = graph = 0
    for c, (frames, label) in enumerate(clips):
        for x, edge_index, edge_type in frames:
            xs.append(x)
            edges.append(edge_index + offset)
            types.append(edge_type)
            batch.append(torch.full((x.size(0),), graph, dtype=torch.long))
            offset += x.size(0)
            graph += 1
        frame_clip += [c] * len(frames)
        frame_labels += [label] * len(frames)
        labels.append(label)
    args = (
        torch.cat(xs),
        torch.cat(edges, 1),
        torch.cat(types),
        torch.cat(batch),
        torch.tensor(frame_clip),
        len(clips),
    )
    return args, torch.tensor(labels), torch.tensor(frame_labels)


def num_graphs(clips) -> int:
    return sum(len(frames) for frames, _ in clips)


def build(temporal: str = "lstm_attn", conv: str = "rgcn", pyg_rgcn: bool = False) -> MRGCN:
    torch.manual_seed(0)
    model = MRGCN(NUM_FEATURES, NUM_RELATIONS, temporal=temporal, conv=conv)
    if pyg_rgcn:  # same weights, PyG's per-relation loop in every relational convolution
        for i, layer in enumerate(model.convs):
            ref = RGCNConv(layer.in_channels, layer.out_channels, NUM_RELATIONS)
            ref.load_state_dict(layer.state_dict())
            model.convs[i] = ref
        ref = RGCNConv(model.pool.scorer.in_channels, 1, NUM_RELATIONS)
        ref.load_state_dict(model.pool.scorer.state_dict())
        model.pool.scorer = ref
    return model


def train_steps(model, batches, per_clip: bool) -> float:
    """Seconds for forward + backward + Adam over ``batches``; ``per_clip`` runs clips one at a time."""
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-4, weight_decay=5e-4)
    loss_fn = torch.nn.CrossEntropyLoss()
    model.train()
    start = time.perf_counter()
    for item in batches:
        optimizer.zero_grad()
        if per_clip:  # the original: every clip of the step through the model on its own
            logits = torch.cat([model(*args).logits for args, _, _ in item])
            labels = torch.cat([labels for _, labels, _ in item])
        else:
            args, labels, _ = item
            logits = model(*args).logits
        loss_fn(logits, labels).backward()
        optimizer.step()
    return time.perf_counter() - start


def best_rate(model, batches, graphs: int, per_clip: bool, repeats: int) -> tuple[float, float]:
    """(graphs/s, seconds) of the fastest of ``repeats`` timed passes, after one warm-up step.

    The best pass is the least disturbed by other processes on a shared machine.
    """
    train_steps(model, batches[:1], per_clip)
    seconds = min(train_steps(model, batches, per_clip) for _ in range(repeats))
    return graphs / seconds, seconds


def bench_training(dataset, batch_clips: int, baseline_clips: int, fast_clips: int, repeats: int) -> None:
    torch.set_num_threads(2)
    order = list(range(len(dataset)))
    random.Random(1).shuffle(order)
    chunks = [[dataset[i] for i in order[s : s + batch_clips]] for s in range(0, len(order), batch_clips)]
    batches = [collate(chunk) for chunk in chunks]
    graphs = num_graphs(dataset)

    def subset(limit, per_clip):
        used = chunks[: max(1, limit // batch_clips)]
        items = (
            [[collate([clip]) for clip in chunk] for chunk in used]
            if per_clip
            else [collate(c) for c in used]
        )
        return items, sum(num_graphs(c) for c in used)

    batched, epoch_s = best_rate(build(), batches, graphs, per_clip=False, repeats=repeats)
    pyg_batches, pyg_graphs = subset(baseline_clips, per_clip=False)
    pyg_rate, _ = best_rate(build(pyg_rgcn=True), pyg_batches, pyg_graphs, per_clip=False, repeats=repeats)
    loop_batches, loop_graphs = subset(baseline_clips, per_clip=True)
    loop_rate, _ = best_rate(build(), loop_batches, loop_graphs, per_clip=True, repeats=repeats)
    fast_batches, fast_graphs = subset(fast_clips, per_clip=True)
    fast_rate, _ = best_rate(
        build(conv="fast_rgcn"), fast_batches, fast_graphs, per_clip=True, repeats=max(1, repeats - 1)
    )

    print(
        f"training: MRGCN 2x64 rgcn + SAGPool 0.5 + add + lstm_attn, {len(dataset)} clips, {graphs} graphs,"
    )
    print(
        f"  batches of {batch_clips} clips, forward + backward + Adam, {torch.get_num_threads()} threads, "
        f"best of {repeats} passes"
    )
    print(f"  batched (this library)                 {batched:9.0f} graphs/s   epoch {epoch_s:6.2f} s")
    print(
        f"  batched, PyG RGCNConv relation loop    {pyg_rate:9.0f} graphs/s   x{batched / pyg_rate:5.1f} faster"
    )
    print(
        f"  one clip at a time (original loop)     {loop_rate:9.0f} graphs/s   x{batched / loop_rate:5.1f} faster"
        f"   (epoch ~{graphs / loop_rate:6.1f} s)"
    )
    print(
        f"  one clip at a time + FastRGCNConv      {fast_rate:9.0f} graphs/s   x{batched / fast_rate:5.1f} faster"
        f"   (epoch ~{graphs / fast_rate:6.1f} s)"
    )
    verdict = "met" if batched >= TARGET_TRAIN_GRAPHS_PER_S else "NOT met"
    print(f"  target >= {TARGET_TRAIN_GRAPHS_PER_S:.0f} graphs/s: {verdict}")


def step_times(predictor, frames, repeats: int) -> list[float]:
    times = []
    for _ in range(repeats):
        predictor.reset()
        for frame in frames:
            start = time.perf_counter()
            predictor.step(*frame)
            times.append(time.perf_counter() - start)
    return times


def prefix_times(model, frames, repeats: int) -> list[float]:
    """Without state: run the batch path over the clip so far at every new frame."""
    model.eval()
    times = []
    for _ in range(repeats):
        for t in range(1, len(frames) + 1):
            start = time.perf_counter()
            with torch.inference_mode():
                args, _, _ = collate([(frames[:t], 0)])
                model(*args).logits[-1].softmax(-1)[1].item()
            times.append(time.perf_counter() - start)
    return times


def bench_streaming(repeats: int) -> None:
    torch.set_num_threads(1)
    gen = torch.Generator().manual_seed(5)
    frames = [make_frame(gen, 15, 40) for _ in range(20)]
    model = build(temporal="lstm_seq")
    predictor = StreamingPredictor(model)
    step_times(predictor, frames, 3)  # warm-up
    ours = step_times(predictor, frames, repeats)
    pyg = step_times(
        StreamingPredictor(build(temporal="lstm_seq", pyg_rgcn=True)), frames, max(5, repeats // 5)
    )
    prefix = prefix_times(model, frames, max(3, repeats // 10))
    med, p95 = statistics.median(ours) * 1e3, statistics.quantiles(ours, n=20)[-1] * 1e3
    pyg_med, prefix_med = statistics.median(pyg) * 1e3, statistics.median(prefix) * 1e3
    print("streaming: MRGCN 2x64 rgcn + SAGPool 0.5 + lstm_seq, 15 nodes / 40 edges per frame, 1 thread")
    print(f"  StreamingPredictor.step                {med:7.3f} ms/frame median, {p95:.3f} ms p95")
    print(
        f"  step with PyG RGCNConv relation loop   {pyg_med:7.3f} ms/frame        x{pyg_med / med:5.1f} slower"
    )
    print(
        f"  batch path over the clip so far        {prefix_med:7.3f} ms/frame        x{prefix_med / med:5.1f} slower"
    )
    verdict = "met" if med <= TARGET_STREAM_MS else "NOT met"
    print(f"  target <= {TARGET_STREAM_MS} ms/frame: {verdict}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--clips", type=int, default=1000, help="clips in the training set")
    parser.add_argument("--batch-clips", type=int, default=32, help="clips per optimizer step")
    parser.add_argument("--baseline-clips", type=int, default=64, help="clips for the two slower baselines")
    parser.add_argument("--fast-clips", type=int, default=32, help="clips for the FastRGCNConv baseline")
    parser.add_argument("--stream-repeats", type=int, default=50, help="passes over a 20-frame clip")
    parser.add_argument("--repeats", type=int, default=3, help="timed passes per training figure (best kept)")
    parser.add_argument("--quick", action="store_true", help="200 clips and fewer repeats")
    args = parser.parse_args()
    if args.quick:
        args.clips, args.stream_repeats, args.repeats = 200, 10, 1
    bench_training(
        make_dataset(args.clips), args.batch_clips, args.baseline_clips, args.fast_clips, args.repeats
    )
    bench_streaming(args.stream_repeats)


if __name__ == "__main__":
    main()
