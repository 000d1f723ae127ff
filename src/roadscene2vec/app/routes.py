"""The JSON API and the file routes of the app (see ``docs`` in the module of each concern)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

from fastapi import APIRouter, HTTPException, Query
from fastapi.responses import Response
from pydantic import BaseModel, ConfigDict, Field

from roadscene2vec.app import catalog
from roadscene2vec.app.config import AppConfig
from roadscene2vec.app.files import file_response
from roadscene2vec.app.paths import DATA_SUFFIXES, clip_folder, list_clip_ids, resolve_file
from roadscene2vec.app.votes import VoteStore

Labeller = Annotated[str, Field(min_length=1, max_length=64, pattern=r"^[\w][\w .@-]*$")]
Segment = tuple[float, float, float, float]  # x1, y1, x2, y2 [px] (a JSON list of 4 numbers)


class _Body(BaseModel):
    model_config = ConfigDict(extra="forbid")


class RatingBody(_Body):
    """A labeller's rating, 1 (safe) .. 5 (risky)."""

    labeller: Labeller
    rating: Annotated[int, Field(ge=1, le=5, strict=True)]


class IgnoreBody(_Body):
    """Mark a clip ignored (``ignore.txt`` = 1) or not."""

    labeller: Labeller
    ignored: Annotated[bool, Field(strict=True)]


class TrimBody(_Body):
    """Kept frames, both ends included; both ``None`` clears the trim."""

    labeller: Labeller
    first_frame: Annotated[int, Field(ge=0, strict=True)] | None = None
    last_frame: Annotated[int, Field(ge=0, strict=True)] | None = None


class CalibrationBody(_Body):
    """Lane-line points of one frame (pixels of its dash-cam image)."""

    clip_id: Annotated[str, Field(max_length=200)]
    frame: Annotated[int, Field(ge=0, strict=True)]
    left: Segment
    right: Segment
    dash: Segment
    lane_width_ft: Annotated[float, Field(gt=0, le=100)] = 12.0
    dash_length_ft: Annotated[float, Field(gt=0, le=200)] = 10.0
    save: bool = False


class AppState:
    """What the routes share: settings, votes database, graph source and model view."""

    def __init__(self, config: AppConfig) -> None:
        from roadscene2vec.app.graphs import GraphSource

        self.config = config
        self.votes = VoteStore(config.votes_path)
        self.graphs = GraphSource(config.store) if config.store is not None else None
        self.model = None
        if config.checkpoint is not None:
            from roadscene2vec.app.model_view import ModelView

            self.model = ModelView(config.checkpoint, config.store)

    def folder(self, clip_id: str) -> Path:
        return clip_folder(self.config.dataset, clip_id)


def _frame_image(state: AppState, clip_id: str, frame: int) -> Path:
    detail = catalog.detail(state.folder(clip_id))
    for item in detail["frame_list"]:
        if item["frame"] == frame and item["dashcam"]:
            return resolve_file(state.config.dataset, item["dashcam"])
    raise HTTPException(404, f"clip {clip_id}: no dash-cam image of frame {frame}")


def api_router(state: AppState) -> APIRouter:
    """Routes under ``/api``."""
    router = APIRouter(prefix="/api")

    @router.get("/info")
    def info() -> dict[str, Any]:
        out: dict[str, Any] = {"dataset": state.config.dataset.name, "store": state.graphs is not None,
                               "model": None if state.model is None else state.model.info()}
        if state.graphs is not None:
            out.update(state.graphs.vocabulary())
        return out

    @router.get("/clips")
    def clips() -> list[dict[str, Any]]:
        labellers = state.votes.labellers()
        return [catalog.summary(state.folder(c), labellers.get(c)) for c in list_clip_ids(state.config.dataset)]

    @router.get("/clips/{clip_id}")
    def clip(clip_id: str) -> dict[str, Any]:
        folder = state.folder(clip_id)
        out = catalog.detail(folder)
        agg = state.votes.aggregate(clip_id)
        out.update(labellers=sorted(agg.votes), votes=agg.votes, baseline_count=agg.baseline_count,
                   history=state.votes.history(clip_id, 50),
                   graph_frames=state.graphs.frames(clip_id) if state.graphs is not None else [])
        return out

    @router.get("/clips/{clip_id}/boxes")
    def boxes(clip_id: str) -> dict[str, Any]:
        from roadscene2vec.app.graphs import boxes_json

        return boxes_json(state.folder(clip_id))

    @router.get("/clips/{clip_id}/graph")
    def graph(clip_id: str, frame: Annotated[int, Query(ge=0)]) -> dict[str, Any]:
        state.folder(clip_id)
        if state.graphs is None:
            raise HTTPException(404, "no scene graphs: start rs2v app with --store STORE")
        out = state.graphs.frame(clip_id, frame)
        if out is None:
            raise HTTPException(404, f"clip {clip_id} frame {frame}: not in the store (not extracted, or trimmed)")
        return out

    @router.get("/clips/{clip_id}/model")
    def model(clip_id: str) -> dict[str, Any]:
        folder = state.folder(clip_id)
        if state.model is None:
            raise HTTPException(404, "no model: start rs2v app with --checkpoint CKPT")
        try:
            return state.model.explain(clip_id, folder)
        except KeyError as exc:
            raise HTTPException(404, str(exc.args[0])) from None

    @router.post("/clips/{clip_id}/rating")
    def rate(clip_id: str, body: RatingBody) -> dict[str, Any]:
        agg = state.votes.rate(state.folder(clip_id), body.labeller, body.rating)
        return {"risk_mean": agg.risk_mean, "risk_count": agg.risk_count, "votes": agg.votes}

    @router.post("/clips/{clip_id}/ignore")
    def ignore(clip_id: str, body: IgnoreBody) -> dict[str, Any]:
        state.votes.set_ignored(state.folder(clip_id), body.labeller, body.ignored)
        return {"ignored": body.ignored}

    @router.post("/clips/{clip_id}/trim")
    def trim(clip_id: str, body: TrimBody) -> dict[str, Any]:
        folder = state.folder(clip_id)
        first, last = body.first_frame, body.last_frame
        if first is None and last is None:
            state.votes.set_trim(folder, body.labeller, None)
            return {"trim": None}
        frames = catalog.frame_numbers(folder)
        if first is None or last is None or not frames:
            raise HTTPException(422, f"first_frame, last_frame: expected both or neither, found {(first, last)}")
        if not (frames[0] <= first <= last <= frames[-1]):
            raise HTTPException(422, f"first_frame..last_frame: expected {frames[0]} <= first <= last <= "
                                     f"{frames[-1]}, found {first}..{last}")
        state.votes.set_trim(folder, body.labeller, (first, last))
        return {"trim": {"first_frame": first, "last_frame": last}}

    @router.get("/next")
    def next_unlabelled(labeller: Annotated[str, Query(min_length=1, max_length=64)],
                        after: Annotated[str | None, Query(max_length=200)] = None) -> dict[str, Any]:
        ids = list_clip_ids(state.config.dataset)
        done = state.votes.voted_clips(labeller)
        start = ids.index(after) + 1 if after in ids else 0
        for clip_id in ids[start:] + ids[:start]:
            if clip_id not in done and not catalog.summary(state.folder(clip_id))["ignored"]:
                return {"clip_id": clip_id}
        return {"clip_id": None}

    @router.post("/calibration")
    def calibration(body: CalibrationBody) -> dict[str, Any]:
        from roadscene2vec.app.calibration import BEV_FILE, calibrate_points

        image = _frame_image(state, body.clip_id, body.frame)
        target = state.config.dataset / BEV_FILE if body.save else None
        return calibrate_points(image, body.left, body.right, body.dash,
                                lane_width_ft=body.lane_width_ft, dash_length_ft=body.dash_length_ft,
                                save_to=target)

    @router.post("/calibration/preview")
    def calibration_preview(body: CalibrationBody) -> Response:
        from roadscene2vec.app.calibration import preview_png

        image = _frame_image(state, body.clip_id, body.frame)
        data = preview_png(image, body.left, body.right, body.dash,
                           lane_width_ft=body.lane_width_ft, dash_length_ft=body.dash_length_ft)
        return Response(data, media_type="image/png")

    return router


def files_router(state: AppState) -> APIRouter:
    """``/files/dataset/<path>`` and ``/files/store/<path>``: images and sidecars, nothing outside."""
    router = APIRouter(prefix="/files")

    @router.get("/dataset/{path:path}")
    def dataset_file(path: str):
        return file_response(resolve_file(state.config.dataset, path, DATA_SUFFIXES))

    @router.get("/store/{path:path}")
    def store_file(path: str):
        if state.config.store is None:
            raise HTTPException(404, "no store: start rs2v app with --store STORE")
        return file_response(resolve_file(state.config.store, path, DATA_SUFFIXES))

    return router
