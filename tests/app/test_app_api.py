"""The app's JSON API (FastAPI TestClient): clips, player data, annotator writes, calibration, model view."""

from __future__ import annotations

import csv
import json
import math

import pytest

from roadscene2vec.sources.original import labels as label_files

HIGHWAY = "0_highway-lanechange"


def test_clips_table_lists_every_clip_with_its_facts(client, app_source):
    rows = client.get("/api/clips").json()
    assert [r["clip_id"] for r in rows] == sorted((p.name for p in app_source.iterdir() if p.is_dir()),
                                                  key=lambda n: int(n.split("_")[0]))
    row = rows[0]
    assert row["scenario"] == "highway-lanechange" and row["frames"] == 15 and row["fps"] == 5.0
    assert row["thumbnail"].startswith(f"{HIGHWAY}/raw_images/") and row["errors"] == []
    assert client.get(f"/files/dataset/{row['thumbnail']}").headers["content-type"] == "image/jpeg"
    assert {r["scenario"] for r in rows} == {"highway-lanechange", "urban"}


def test_clip_detail_has_frames_events_and_graph_frames(client):
    clip = client.get(f"/api/clips/{HIGHWAY}").json()
    assert len(clip["frame_list"]) == 15 and clip["graph_frames"] == [f["frame"] for f in clip["frame_list"]]
    first = clip["frame_list"][0]
    assert first["dashcam"].endswith(".jpg") and first["topdown"].startswith(f"{HIGHWAY}/topdown_images/")
    assert clip["has_boxes"] and all(clip["frame_list"][0]["frame"] <= e["frame"] for e in clip["events"])
    boxes = client.get(f"/api/clips/{HIGHWAY}/boxes").json()
    assert set(boxes) <= {str(f["frame"]) for f in clip["frame_list"]} and any(boxes.values())


def test_graph_of_a_frame_matches_the_store(client, app_store):
    from roadscene2vec.store import SceneGraphStore

    store = SceneGraphStore(app_store)
    graphs = store.graphs(HIGHWAY)
    frame = int(graphs.frame_index[3])
    got = client.get(f"/api/clips/{HIGHWAY}/graph", params={"frame": frame}).json()
    g = graphs.frame(3)
    assert [n["id"] for n in got["nodes"]] == list(g.node_ids)
    assert len(got["edges"]) == g.edge_index.shape[1]
    ego = got["nodes"][g.node_ids.index("ego")]
    assert ego["kind"] == "ego" and ego["x_m"] == 0.0
    assert all(e["color"] == store.extraction.relation_colors.get(e["relation"], "gray") for e in got["edges"])
    assert client.get(f"/api/clips/{HIGHWAY}/graph", params={"frame": 99999}).status_code == 404


def _label(folder):
    return label_files.parse_label_text((folder / "label.txt").read_text(), folder / "label.txt")


def test_votes_average_with_the_earlier_label_and_replace_a_labellers_own(client, dataset):
    folder = dataset / HIGHWAY
    before_mean, before_count = _label(folder)
    r = client.post(f"/api/clips/{HIGHWAY}/rating", json={"labeller": "ann", "rating": 5}).json()
    assert r["risk_count"] == before_count + 1
    assert r["risk_mean"] == pytest.approx((before_mean * before_count + 5) / (before_count + 1))
    client.post(f"/api/clips/{HIGHWAY}/rating", json={"labeller": "ann", "rating": 4})
    r = client.post(f"/api/clips/{HIGHWAY}/rating", json={"labeller": "bob", "rating": 1}).json()
    assert r["votes"] == {"ann": 4, "bob": 1} and r["risk_count"] == before_count + 2
    expected = (before_mean * before_count + 4 + 1) / (before_count + 2)
    text = (folder / "label.txt").read_text()
    assert text == f"{expected - 3!r}, {before_count + 2}\n"  # the original's "<mean - 3>, <count>"
    clip = client.get(f"/api/clips/{HIGHWAY}").json()
    assert clip["risk_mean"] == pytest.approx(expected) and clip["labellers"] == ["ann", "bob"]
    assert [h["value"] for h in clip["history"] if h["kind"] == "rating"] == [1, 4, 5]  # history, newest first
    assert (folder / "ignore.txt").read_text().strip() == "0"


def test_ignore_and_trim_write_the_files_and_extraction_honours_them(client, dataset, tmp_path):
    from roadscene2vec.extract import load_extraction_config
    from roadscene2vec.ingest import ExtractOptions, extract_dataset
    from roadscene2vec.store import SceneGraphStore

    urban = "1_urban"
    assert client.post(f"/api/clips/{urban}/ignore", json={"labeller": "ann", "ignored": True}).status_code == 200
    assert (dataset / urban / "ignore.txt").read_text().strip() == "1"
    frames = [f["frame"] for f in client.get(f"/api/clips/{HIGHWAY}").json()["frame_list"]]
    kept = (frames[3], frames[9])
    r = client.post(f"/api/clips/{HIGHWAY}/trim", json={"labeller": "ann", "first_frame": kept[0], "last_frame": kept[1]})
    assert r.status_code == 200
    meta = json.loads((dataset / HIGHWAY / "metadata.txt").read_text())
    assert meta["rs2v_trim"] == {"first_frame": kept[0], "last_frame": kept[1]} and "scenario" in meta
    assert len(list((dataset / HIGHWAY / "raw_images").iterdir())) == 15  # nothing deleted
    rows = {r["clip_id"]: r for r in client.get("/api/clips").json()}
    assert rows[urban]["ignored"] and rows[HIGHWAY]["trim"] == {"first_frame": kept[0], "last_frame": kept[1]}
    extract_dataset(dataset, tmp_path / "store", load_extraction_config(), ExtractOptions())
    store = SceneGraphStore(tmp_path / "store")
    assert urban not in store
    assert store.graphs(HIGHWAY).frame_index.tolist() == frames[3:10]
    assert client.post(f"/api/clips/{HIGHWAY}/trim", json={"labeller": "ann"}).json() == {"trim": None}
    assert "rs2v_trim" not in json.loads((dataset / HIGHWAY / "metadata.txt").read_text())


def test_next_unlabelled_skips_rated_and_ignored_clips(client):
    ids = [r["clip_id"] for r in client.get("/api/clips").json()]
    assert client.get("/api/next", params={"labeller": "cy"}).json()["clip_id"] == ids[0]
    client.post(f"/api/clips/{ids[0]}/rating", json={"labeller": "cy", "rating": 2})
    client.post(f"/api/clips/{ids[1]}/ignore", json={"labeller": "cy", "ignored": True})
    assert client.get("/api/next", params={"labeller": "cy", "after": ids[0]}).json()["clip_id"] == ids[2]
    assert client.get("/api/next", params={"labeller": "dee", "after": ids[-1]}).json()["clip_id"] == ids[0]


POINTS = {"left": [100, 170, 150, 110], "right": [220, 170, 170, 110], "dash": [160, 120, 160, 140]}


def test_calibration_is_the_cli_computation_and_saves_bev_json(client, dataset):
    from roadscene2vec.images.bev_loader import load_bev
    from roadscene2vec.images.calibrate import calibrate

    clip = client.get(f"/api/clips/{HIGHWAY}").json()
    frame = clip["frame_list"][0]["frame"]
    body = {"clip_id": HIGHWAY, "frame": frame, **POINTS}
    got = client.post("/api/calibration", json=body).json()
    expected = calibrate(320, 180, tuple(POINTS["left"]), tuple(POINTS["right"]), tuple(POINTS["dash"]))
    assert got["bev"] == expected.bev.to_json() and got["saved"] is None and not (dataset / "bev.json").exists()
    preview = client.post("/api/calibration/preview", json=body)
    assert preview.headers["content-type"] == "image/png" and preview.content[:4] == b"\x89PNG"
    assert client.post("/api/calibration", json={**body, "save": True}).json()["saved"] == "bev.json"
    assert load_bev(dataset / "bev.json") == expected.bev
    bad = client.post("/api/calibration", json={**body, "left": [100, 170, 220, 170]})
    assert bad.status_code == 422 and "left_line" in bad.json()["error"]


def test_model_view_is_the_numbers_rs2v_explain_writes(make_client, dataset, app_store, app_run, tmp_path):
    from roadscene2vec.explain import explain_all, open_inputs

    client = make_client(dataset, app_store, app_run)
    info = client.get("/api/info").json()["model"]
    assert info["model"] == "mrgcn" and 0 < info["threshold"] < 1
    got = client.get(f"/api/clips/{HIGHWAY}/model").json()
    with open_inputs(app_run, app_store, clip_ids=[HIGHWAY]) as inputs:
        (done,) = explain_all(inputs, tmp_path / "explain", top_k=1)
    with open(tmp_path / "explain" / done.attention, newline="") as handle:
        attention = list(csv.DictReader(handle))
    assert [f["frame"] for f in got["frames"]] == [int(r["frame"]) for r in attention]
    for mine, theirs in zip(got["frames"], attention, strict=True):
        assert mine["attention"] == pytest.approx(float(theirs["attn_weights"]), abs=1e-6)
        assert mine["prob"] == pytest.approx(float(theirs["risk_prob"]), abs=1e-6)
    assert got["risk_prob"] == pytest.approx(done.row["risk_prob"], abs=1e-6)
    assert got["has_attention"] and got["has_pooling"]
    assert sum(f["attention"] for f in got["frames"]) == pytest.approx(1.0, abs=1e-5)
    with open(tmp_path / "explain" / done.node_scores, newline="") as handle:
        for row in csv.DictReader(handle):
            node = got["node_scores"][row["frame"]][row["node_id"]]
            assert node["kept"] == (row["kept"] == "True")
            if row["score"]:
                assert node["score"] == pytest.approx(float(row["score"]), abs=1e-6)
            else:
                assert node["score"] is None or math.isnan(node["score"])


def test_without_store_or_model_the_views_say_what_to_start(make_client, dataset):
    client = make_client(dataset)
    assert client.get("/api/info").json()["store"] is False
    r = client.get(f"/api/clips/{HIGHWAY}/graph", params={"frame": 20})
    assert r.status_code == 404 and "--store" in r.json()["error"]
    r = client.get(f"/api/clips/{HIGHWAY}/model")
    assert r.status_code == 404 and "--checkpoint" in r.json()["error"]


def test_front_end_is_served_from_the_package_without_any_network_url(client):
    from roadscene2vec.app.server import STATIC_DIR

    page = client.get("/")
    assert page.status_code == 200 and "/static/js/main.js" in page.text
    for path in sorted(STATIC_DIR.rglob("*")):
        if path.is_file():
            text = path.read_text()
            assert "http://" not in text.replace("http://www.w3.org/2000/svg", "") and "https://" not in text, path
            rel = path.relative_to(STATIC_DIR).as_posix()
            r = client.get(f"/static/{rel}")
            assert r.status_code == 200, rel
    assert client.get("/static/js/main.js").headers["content-type"].startswith("text/javascript")
    assert client.get("/docs").status_code == 404  # FastAPI's CDN-backed pages are off
