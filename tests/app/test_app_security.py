"""Only files under the dataset root, the store and the app's assets are served; bad requests get a 4xx."""

from __future__ import annotations

import os

import pytest

from roadscene2vec.app import AppConfig
from roadscene2vec.errors import ConfigError, MissingExtraError

HIGHWAY = "0_highway-lanechange"
SECRET = "TOPSECRET-do-not-serve"


@pytest.fixture
def rigged(dataset, tmp_path):
    """The dataset with a secret file beside it and symlinks that lead out of the root."""
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.txt").write_text(SECRET)
    (outside / "secret.jpg").write_text(SECRET)
    (tmp_path / "secret.txt").write_text(SECRET)
    os.symlink(outside, dataset / "link_out")
    os.symlink(outside / "secret.jpg", dataset / HIGHWAY / "raw_images" / "evil.jpg")
    (outside / "raw_images").mkdir()
    (outside / "raw_images" / "00000001.jpg").write_text(SECRET)
    os.symlink(outside, dataset / "9_evil")
    return dataset


ATTEMPTS = [
    "/files/dataset/../secret.txt", "/files/dataset/../../etc/passwd", "/files/dataset/%2e%2e/secret.txt",
    "/files/dataset/%2e%2e%2fsecret.txt", "/files/dataset/..%2fsecret.txt", "/files/dataset/..%2Fsecret.txt",
    "/files/dataset/%252e%252e/secret.txt", "/files/dataset/..%252fsecret.txt", "/files/dataset//etc/passwd",
    "/files/dataset/%2fetc%2fpasswd", "/files/dataset/..\\secret.txt", "/files/dataset/..%5csecret.txt",
    f"/files/dataset/{HIGHWAY}/../../secret.txt", f"/files/dataset/{HIGHWAY}/raw_images/../../../secret.txt",
    f"/files/dataset/{HIGHWAY}/%2e%2e/%2e%2e/secret.txt", "/files/dataset/link_out/secret.txt",
    f"/files/dataset/{HIGHWAY}/raw_images/evil.jpg", "/files/dataset/9_evil/raw_images/00000001.jpg",
    "/files/dataset/%00", f"/files/dataset/{HIGHWAY}/label.txt%00.jpg", "/files/dataset/.hidden",
    "/files/dataset/rs2v-labels.sqlite", f"/files/dataset/%2e/{HIGHWAY}/label.txt", f"/files/dataset/{HIGHWAY}//label.txt",
    "/files/dataset/....//secret.txt", "/files/dataset/..;/secret.txt", "/files/dataset/%c0%ae%c0%ae/secret.txt",
    "/files/dataset/C:/Windows/win.ini", "/files/dataset/~/secret.txt", "/files/dataset/file:///etc/passwd",
    "/files/store/../secret.txt", "/files/store/%2e%2e/%2e%2e/secret.txt", "/static/../server.py",
    "/static/%2e%2e/server.py", "/static/js/../../server.py", "/static/..%2fserver.py", "/static/server.py",
    "/api/clips/..%2f..%2fetc", "/api/clips/%2e%2e/boxes", "/api/clips/9_evil", "/api/clips/9_evil/boxes",
    f"/api/clips/{HIGHWAY}%2f..%2f..%2fx/graph?frame=1", "/api/clips/%2Fetc%2Fpasswd", "/api/clips/link_out",
]


def test_path_traversal_is_refused(make_client, rigged, app_store):
    assert len(ATTEMPTS) >= 30
    client = make_client(rigged, app_store)
    for url in ATTEMPTS:
        r = client.get(url)
        assert r.status_code in (400, 404), (url, r.status_code)
        assert SECRET not in r.text and "Traceback" not in r.text, url
        assert "error" in r.json() or r.status_code == 404, url
    listed = {row["clip_id"] for row in client.get("/api/clips").json()}
    assert "9_evil" not in listed and HIGHWAY in listed
    assert client.get(f"/files/dataset/{HIGHWAY}/label.txt").status_code == 200  # the real files still are


MALFORMED = [
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "ann", "rating": "5"}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "ann", "rating": 0}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "ann", "rating": 6}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "ann", "rating": 3.5}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"rating": 3}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "", "rating": 3}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "<script>", "rating": 3}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "x" * 65, "rating": 3}),
    ("post", f"/api/clips/{HIGHWAY}/rating", {"labeller": "ann", "rating": 3, "admin": True}),
    ("post", f"/api/clips/{HIGHWAY}/rating", [1, 2]),
    ("post", "/api/clips/77_nothing/rating", {"labeller": "ann", "rating": 3}),
    ("post", f"/api/clips/{HIGHWAY}/ignore", {"labeller": "ann", "ignored": "yes"}),
    ("post", f"/api/clips/{HIGHWAY}/trim", {"labeller": "ann", "first_frame": 22}),
    ("post", f"/api/clips/{HIGHWAY}/trim", {"labeller": "ann", "first_frame": 30, "last_frame": 22}),
    ("post", f"/api/clips/{HIGHWAY}/trim", {"labeller": "ann", "first_frame": 0, "last_frame": 9999}),
    ("post", f"/api/clips/{HIGHWAY}/trim", {"labeller": "ann", "first_frame": -1, "last_frame": 22}),
    ("get", f"/api/clips/{HIGHWAY}/graph?frame=-1", None),
    ("get", f"/api/clips/{HIGHWAY}/graph?frame=abc", None),
    ("get", f"/api/clips/{HIGHWAY}/graph", None),
    ("get", "/api/next", None),
    ("post", "/api/calibration", {"clip_id": HIGHWAY, "frame": 20, "left": [1, 2, 3], "right": [1, 2, 3, 4],
                                  "dash": [1, 2, 3, 4]}),
    ("post", "/api/calibration", {"clip_id": "../x", "frame": 20, "left": [1, 2, 3, 4], "right": [1, 2, 3, 4],
                                  "dash": [1, 2, 3, 4]}),
    ("post", "/api/calibration", {"clip_id": HIGHWAY, "frame": 5, "left": [1, 2, 3, 4], "right": [1, 2, 3, 4],
                                  "dash": [1, 2, 3, 4]}),
    ("post", "/api/calibration", {"clip_id": HIGHWAY, "frame": 20, "left": [0, 0, 0, 0], "right": [1, 2, 3, 4],
                                  "dash": [1, 2, 3, 4]}),
    ("post", "/api/calibration/preview", {"clip_id": HIGHWAY, "frame": 20, "left": [1e9, 2, 3, 4],
                                          "right": [1, 2, 3, 4], "dash": [1, 2, 3, 4]}),
    ("get", "/api/nothing", None),
    ("delete", f"/api/clips/{HIGHWAY}", None),
]


def test_malformed_requests_get_a_4xx_with_a_message(client):
    for method, url, body in MALFORMED:
        r = getattr(client, method)(url, json=body) if method == "post" else client.request(method.upper(), url)
        assert 400 <= r.status_code < 500, (method, url, body, r.status_code, r.text)
        assert r.json()["error"] and "Traceback" not in r.text, (url, r.text)
    raw = client.post(f"/api/clips/{HIGHWAY}/rating", content=b"{not json", headers={"Content-Type": "application/json"})
    assert raw.status_code == 422 and "Traceback" not in raw.text
    form = client.post(f"/api/clips/{HIGHWAY}/rating", data={"labeller": "ann", "rating": "3"})
    assert form.status_code == 415  # what a cross-site form could send is refused


def test_an_unexpected_failure_is_a_500_without_traceback(client, monkeypatch):
    from roadscene2vec.app import catalog

    def broken(*args, **kwargs):
        raise RuntimeError("secret internals")

    monkeypatch.setattr(catalog, "summary", broken)
    r = client.get("/api/clips")
    assert r.status_code == 500 and "Traceback" not in r.text and "secret internals" not in r.text
    assert "RuntimeError" in r.json()["error"]


def test_other_hosts_need_the_token_on_every_request(make_client, dataset):
    token = "t" * 24
    with pytest.raises(ConfigError, match="token"):
        AppConfig(dataset, host="0.0.0.0")
    client = make_client(dataset, host="0.0.0.0", token=token, base_url="http://10.1.2.3:8765")
    for url in ("/", "/api/clips", "/static/style.css", f"/files/dataset/{HIGHWAY}/label.txt"):
        assert client.get(url).status_code == 401, url
    assert client.get("/api/clips", headers={"Authorization": f"Bearer {'x' * 24}"}).status_code == 401
    assert client.get("/api/clips", headers={"Authorization": f"Bearer {token}"}).status_code == 200
    assert client.get("/api/clips", headers={"X-RS2V-Token": token}).status_code == 200
    first = client.get(f"/?token={token}")
    assert first.status_code == 200 and "rs2v_token" in first.headers.get("set-cookie", "")
    assert client.get(f"/files/dataset/{HIGHWAY}/label.txt").status_code == 200  # the cookie now


def test_loopback_app_refuses_foreign_host_headers(client):
    assert client.get("/api/info").status_code == 200
    r = client.get("/api/info", headers={"Host": "attacker.example"})
    assert r.status_code == 400 and "Host" in r.json()["error"]


def test_missing_web_extra_names_it(monkeypatch, dataset):
    import sys

    from roadscene2vec.app import create_app

    monkeypatch.setitem(sys.modules, "fastapi", None)
    with pytest.raises(MissingExtraError, match=r"roadscene2vec\[web\]"):
        create_app(AppConfig(dataset))


def test_cli_warns_and_prints_a_token_for_another_host(dataset, monkeypatch):
    import uvicorn
    from typer.testing import CliRunner

    from roadscene2vec.cli.main import app

    served = {}
    monkeypatch.setattr(uvicorn, "run", lambda web_app, **kw: served.update(kw))
    result = CliRunner().invoke(app, ["app", str(dataset), "--host", "0.0.0.0", "--port", "8790"])
    assert result.exit_code == 0, result.output
    assert "warning" in result.output and "token" in result.output and served == {"host": "0.0.0.0", "port": 8790,
                                                                                  "log_level": "warning"}
    result = CliRunner().invoke(app, ["app", str(dataset)])
    assert result.exit_code == 0 and "http://127.0.0.1:8765/" in result.output and "token" not in result.output
    result = CliRunner().invoke(app, ["app", str(dataset / "nope")])
    assert result.exit_code == 2 and "DATASET" in result.output
