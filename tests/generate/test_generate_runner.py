"""Runner: request planning, scoring when the adapter did not, atomic writes, resume (no SUMO)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from roadscene2vec.errors import ConfigError
from roadscene2vec.generate import GenerateConfig, generate_dataset, plan_requests
from roadscene2vec.generate.registry import register_simulator
from roadscene2vec.generate.runner import MANIFEST, clip_seed
from roadscene2vec.sources.dataset import load_dataset

register_simulator("fake-runner-test", "fixtures.generate_fakes:FakeSimulator", replace=True)


def _config(out: Path, **changes) -> GenerateConfig:
    base = dict(out_dir=out, simulator="fake-runner-test", scenarios=("straight",), clips=8, seed=5,
                duration_s=1.0, images=False, topdown=False)
    return GenerateConfig(**{**base, **changes})


def test_requests_depend_only_on_seed_and_number(tmp_path: Path):
    a = plan_requests(_config(tmp_path, clips=6))
    b = plan_requests(_config(tmp_path, clips=10, workers=3))
    assert a == b[:6]
    assert len({r.seed for r in b}) == 10
    assert plan_requests(_config(tmp_path, seed=6))[0].seed != a[0].seed
    assert clip_seed(5, 3) == a[3].seed


def test_risky_share_is_exact_per_scenario_and_severities_cycle(tmp_path: Path):
    config = _config(tmp_path, clips=24, scenarios=("a", "b"), risky_share=0.5)
    requests = plan_requests(config)
    for name in ("a", "b"):
        severities = [r.options["severity"] for r in requests if r.scenario == name]
        assert sum(1 for s in severities if s) == 6
        assert sorted(s for s in severities if s) == [1, 1, 2, 2, 3, 3]
    assert all(r.options["severity"] == 0 for r in plan_requests(_config(tmp_path, risky_share=0.0)))


def test_generate_scores_writes_and_reads_back(tmp_path: Path):
    out = tmp_path / "ds"
    seen = []
    report = generate_dataset(_config(out), progress=seen.append)
    assert report.count("written") == 8 and not report.failed and len(seen) == 8
    loaded = load_dataset(out)
    assert [c.clip_id for c in loaded.clips] == [f"{n}_straight" for n in range(8)]
    by_id = {o.clip_id: o for o in report.outcomes}
    for clip in loaded.clips:
        outcome = by_id[clip.clip_id]
        assert clip.labels.risk_mean == outcome.risk_score  # the runner scored the fake clips
        safety = json.loads((out / clip.clip_id / "rs2v" / "safety.json").read_text())
        assert safety["measures"]["risk_score"] == clip.labels.risk_mean
        assert (out / clip.clip_id / "label.txt").read_text().startswith(f"{clip.labels.risk_mean - 3.0}")
    severities = {o.severity: o.risk_score for o in report.outcomes}
    assert severities[0] < severities[2] < severities[3] == 5
    balance = report.label_balance()["all"]
    assert sum(balance.values()) == 8 and balance["collision"] == report.count("written") - sum(
        1 for o in report.outcomes if not o.collision)


def test_rerun_resumes_without_duplicates_and_cleans_leftovers(tmp_path: Path):
    out = tmp_path / "ds"
    first = generate_dataset(_config(out, clips=4))
    stale = out / ".5_straight.tmp-abc"
    stale.mkdir()
    (stale / "half.json").write_text("{")
    second = generate_dataset(_config(out, clips=6))
    assert [o.status for o in second.outcomes] == ["existing"] * 4 + ["written"] * 2
    assert not stale.exists()
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == sorted(f"{n}_straight" for n in range(6))
    again = generate_dataset(_config(out, clips=6))
    assert again.count("written") == 0 and first.count("written") == 4


def test_rerun_with_other_settings_is_refused(tmp_path: Path):
    out = tmp_path / "ds"
    generate_dataset(_config(out, clips=2))
    with pytest.raises(ConfigError, match="seed"):
        generate_dataset(_config(out, clips=2, seed=99))
    assert json.loads((out / MANIFEST).read_text())["config"]["seed"] == 5


def test_images_boxes_and_camera_sidecars(tmp_path: Path):
    out = tmp_path / "ds"
    report = generate_dataset(_config(out, clips=1, images=True, topdown=True, image_size=(320, 180)))
    folder = out / report.outcomes[0].clip_id
    frames = sorted(p.name for p in (folder / "raw_images").iterdir())
    assert len(frames) == 10 and len(list((folder / "topdown_images").iterdir())) == 10
    camera = json.loads((folder / "rs2v" / "camera.json").read_text())
    assert camera["image_size_px"] == [320, 180]
    boxes = json.loads((folder / "rs2v" / "boxes.json").read_text())["frames"]
    assert set(boxes) == {str(i) for i in range(10)}
    assert any(box["actor_id"] == "lead" for frame in boxes.values() for box in frame)


def test_images_encoded_in_a_thread_are_the_images_encoded_inline(tmp_path: Path):
    from roadscene2vec.generate.produce import ClipProducer
    from roadscene2vec.generate.registry import create_simulator

    written = {}
    for name, threaded in (("inline", False), ("thread", True)):
        config = _config(tmp_path / name, clips=2, images=True, topdown=True, image_size=(160, 90))
        producer = ClipProducer(config, create_simulator(config.simulator, {}))
        if not threaded:
            producer._encoder = None
        elif producer._encoder is None:  # a one-core machine: no spare core, no thread
            pytest.skip("no core to spare for the encoder thread")
        for request in plan_requests(config):
            assert producer.produce(request).status == "written"
        written[name] = {p.relative_to(tmp_path / name): p.read_bytes()
                         for p in sorted((tmp_path / name).rglob("*")) if p.is_file() and p.suffix in (".jpg", ".json")}
    assert len(written["thread"]) > 40 and written["thread"] == written["inline"]


def test_a_clip_that_cannot_be_written_is_reported_failed(tmp_path: Path, monkeypatch):
    import roadscene2vec.sources.original as original

    real = original.write_clip

    def flaky(clip, *args, **kwargs):
        if clip.clip_id == "1_straight":
            raise OSError(28, "No space left on device")
        return real(clip, *args, **kwargs)

    monkeypatch.setattr(original, "write_clip", flaky)
    report = generate_dataset(_config(tmp_path / "ds", clips=3))
    assert [o.status for o in report.outcomes] == ["written", "failed", "written"]
    assert "No space left" in report.failed[0].error
    assert sorted(p.name for p in (tmp_path / "ds").iterdir() if p.is_dir()) == ["0_straight", "2_straight"]


def test_an_adapter_safety_record_is_used_not_recomputed(tmp_path: Path, monkeypatch):
    import roadscene2vec.generate.produce as produce
    from fixtures.generate_fakes import FakeSimulator
    from roadscene2vec.generate.produce import ClipProducer
    from roadscene2vec.safety.risk import safety_record, score_clip
    from roadscene2vec.sources.protocol import ClipRequest

    class ScoringFake(FakeSimulator):
        def simulate(self, request):
            simulated = super().simulate(request)
            clip = simulated.clip
            assessment = score_clip(clip.frames, collision_frame=clip.labels.collision_frame,
                                    frame_period_s=clip.frame_period_s)
            clip = clip.__class__(clip.clip_id, clip.frames, clip.frame_period_s, assessment.labels, clip.metadata)
            return simulated.__class__(clip=clip, road_map=simulated.road_map,
                                       scenario_record={**simulated.scenario_record,
                                                        "safety": safety_record(assessment)})

    def no_second_scoring(*args, **kwargs):
        raise AssertionError("the clip was scored a second time")

    monkeypatch.setattr(produce, "score_clip", no_second_scoring)
    producer = ClipProducer(_config(tmp_path / "ds"), ScoringFake())
    outcome = producer.produce(ClipRequest(clip_number=0, scenario="straight", seed=1, fps_hz=10.0, duration_s=1.0,
                                           options={"severity": 2}))
    assert outcome.status == "written"
    saved = json.loads((tmp_path / "ds" / "0_straight" / "rs2v" / "safety.json").read_text())
    assert saved["measures"]["risk_score"] == outcome.risk_score and len(saved["per_frame"]) == 10


def test_injections_are_checked_before_any_clip_is_made(tmp_path: Path):
    from roadscene2vec.generate.runner import check_run

    register_simulator("fake-injecting-test", "fixtures.generate_fakes:InjectingFakeSimulator", replace=True)
    with pytest.raises(ConfigError, match=r"injects no unsafe behaviour.*\['cut_in'\]"):
        check_run(_config(tmp_path / "a", injections=("cut_in",)))  # the plain fake has no injections
    mixed = _config(tmp_path / "b", simulator="fake-injecting-test", scenarios=("straight", "crossing"),
                    injections=("red_light",))
    with pytest.raises(ConfigError, match=r"scenario 'straight' .* supports hard_brake, found \['red_light'\]"):
        generate_dataset(mixed)
    assert not (tmp_path / "b").exists()
    check_run(_config(tmp_path / "c", simulator="fake-injecting-test", injections=("hard_brake",)))


def test_planned_shares_are_exact_and_nested(tmp_path: Path):
    config = _config(tmp_path, clips=1043, risky_share=0.6, collision_share=0.3, near_miss_share=0.15)
    severities = [r.options["severity"] for r in plan_requests(config)]
    counts = {s: severities.count(s) for s in range(4)}
    assert counts == {3: 313, 2: 157, 1: 156, 0: 417}
    prefix = severities[:100]  # exact over any prefix too
    assert (prefix.count(3), sum(1 for s in prefix if s)) == (30, 60)
    retries = [r.options.get("collision_retries") for r in plan_requests(_config(tmp_path, clips=10, risky_share=0.5,
                                                                                 collision_share=0.5, collision_retries=2))]
    assert retries == [2 if i % 2 == 0 else None for i in range(10)]


def test_shares_are_validated(tmp_path: Path):
    with pytest.raises(ConfigError, match="risky_share"):
        _config(tmp_path, risky_share=0.2, collision_share=0.3)
    with pytest.raises(ConfigError, match="collision_share"):
        _config(tmp_path, collision_share=1.5)
    with pytest.raises(ConfigError, match="collision_retries"):
        _config(tmp_path, collision_retries=-1)


def test_collision_level_clips_are_retried_until_they_collide(tmp_path: Path):
    """The retry loop re-simulates with derived seeds; the attempts are recorded in scenario.json."""
    from roadscene2vec.generate.produce import ClipProducer, retry_seed
    from roadscene2vec.sources.protocol import ClipRequest

    calls = []

    class Flaky:
        name = "flaky"

        def __init__(self, inner):
            self.inner = inner

        def scenarios(self):
            return self.inner.scenarios()

        def simulate(self, request):
            calls.append(request)
            import dataclasses

            out = self.inner.simulate(request)
            collided = len(calls) >= 3  # the first two attempts miss
            labels = dataclasses.replace(out.clip.labels, collision=collided,
                                         collision_frame=out.clip.frames[-1].frame_index if collided else None,
                                         risk_mean=None)
            return dataclasses.replace(out, clip=dataclasses.replace(out.clip, labels=labels), scenario_record={})

    from fixtures.generate_fakes import FakeSimulator

    producer = ClipProducer(_config(tmp_path), Flaky(FakeSimulator()))
    request = ClipRequest(clip_number=0, scenario="straight", seed=11, duration_s=1.0,
                          options={"severity": 3, "collision_retries": 4})
    outcome = producer.produce(request)
    assert outcome.collision and len(calls) == 3
    assert [c.seed for c in calls] == [11, retry_seed(11, 1), retry_seed(11, 2)]
    assert all("collision_retries" not in c.options for c in calls)
    record = json.loads((tmp_path / outcome.clip_id / "rs2v" / "scenario.json").read_text())
    assert record["collision_attempts"] == 3
