"""The HTTP side of ``copterlab serve``: a FastAPI app with the JSON API and the page.

Routes (docs/web.md; the OpenAPI document is at ``/openapi.json``, its page at ``/docs``):

- ``GET /`` the page; ``/static/…`` its script and styles (package data, no CDN);
- ``GET /api/catalog`` the parts; ``POST /api/catalog/upload`` check and keep a catalog;
- ``GET /api/evaluate`` the ``copterlab evaluate --json`` object of one build;
- ``GET /api/build`` that object plus what the page shows (parts, hover with the payload,
  remarks); ``GET /api/charts`` the page's three charts;
- ``GET /api/search`` the search as a stream of server-sent events (progress, then the
  result); ``POST /api/search/cancel`` stops the client's search;
- ``GET /api/mission`` a delivery mission (and optionally a Monte-Carlo) of the build.

Bad input answers 400 with ``{"error": "one line"}``; a 500 is a bug.
"""

from __future__ import annotations

import asyncio
import contextlib
import json
import logging
import secrets
import threading
import time
from pathlib import Path
from typing import Annotated

from fastapi import Depends, FastAPI, File, Request, UploadFile
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, StreamingResponse
from fastapi.staticfiles import StaticFiles

from copterlab.errors import CopterlabError
from copterlab.web import queries as Q
from copterlab.web import service as S

STATIC = Path(__file__).parent / "static"
CLIENT_COOKIE = "copterlab_client"
SEARCH_CHUNK_SETS = 1 << 19
"""Sets per progress call of a web search (the CLI's chunk is 2^21): progress and a cancel
are seen every few milliseconds."""
UPLOAD_OVERHEAD_BYTES = 64 * 1024
"""Room for the multipart headers of an upload beyond its files' own limit [B]."""
HEARTBEAT_S = 0.1
"""How often a search stream reports (and notices a client that left) [s]."""

log = logging.getLogger("copterlab.web")


class SearchJob:
    """One search running on its own thread; :meth:`cancel` stops it between chunks."""

    def __init__(self, client: str, catalog, options, kwargs: dict, lock: threading.Lock):
        self.client = client
        self._catalog, self._options, self._kwargs, self._lock = catalog, options, kwargs, lock
        self.cancelled = threading.Event()
        self.finished = threading.Event()
        self.state = "queued"
        self.done, self.total = 0, 0
        self.result = None
        self.error: str | None = None
        self.thread = threading.Thread(target=self._run, daemon=True,
                                       name=f"copterlab-search-{client[:8]}")

    def cancel(self) -> None:
        self.cancelled.set()

    def _progress(self, done: int, total: int) -> None:
        self.done, self.total = int(done), int(total)
        if self.cancelled.is_set():
            raise KeyboardInterrupt  # the search's own way to stop between chunks

    def _run(self) -> None:
        from copterlab.design.options import SearchExecution
        from copterlab.design.search import search

        try:
            while not self._lock.acquire(timeout=0.05):  # one search at a time
                if self.cancelled.is_set():
                    self.state = "cancelled"
                    return
            try:
                if self.cancelled.is_set():
                    self.state = "cancelled"
                    return
                self.state = "running"
                result = search(self._catalog, options=self._options, **self._kwargs,
                                execution=SearchExecution(progress=self._progress,
                                                          chunk_sets=SEARCH_CHUNK_SETS))
                if not result.complete or self.cancelled.is_set():
                    self.state = "cancelled"
                    return
                self.result = S.search_document(result)
                self.state = "done"
            finally:
                self._lock.release()
        except CopterlabError as e:
            self.error, self.state = " ".join(str(e).split()), "error"
        except Exception as e:  # a bug: say so on the stream, log the traceback
            log.exception("search failed")
            self.error, self.state = f"internal error: {type(e).__name__}: {e}", "error"
        finally:
            self.finished.set()


class Searches:
    """The running searches, at most one per client; a new one replaces the old."""

    def __init__(self):
        self._jobs: dict[str, SearchJob] = {}
        self._guard = threading.Lock()
        self.run_lock = threading.Lock()

    def start(self, job: SearchJob) -> None:
        with self._guard:
            old = self._jobs.get(job.client)
            self._jobs[job.client] = job
        if old is not None:
            old.cancel()
        job.thread.start()

    def cancel(self, client: str) -> bool:
        with self._guard:
            job = self._jobs.get(client)
        if job is None or job.finished.is_set():
            return False
        job.cancel()
        return True

    def forget(self, job: SearchJob) -> None:
        with self._guard:
            if self._jobs.get(job.client) is job:
                del self._jobs[job.client]

    def running(self) -> int:
        with self._guard:
            return sum(1 for j in self._jobs.values() if not j.finished.is_set())


def _error(status: int, message: str) -> JSONResponse:
    return JSONResponse({"error": " ".join(str(message).split())}, status_code=status)


def _client_id(request: Request) -> str:
    return (request.cookies.get(CLIENT_COOKIE) or request.headers.get("x-copterlab-client")
            or (request.client.host if request.client else "anonymous"))


def create_app(catalog: str | Path | None = None) -> FastAPI:
    """The app; ``catalog`` is the operator's ``--catalog`` (``thesis``, ``market`` or a
    folder, then called ``local``), the catalog the page opens with."""
    from copterlab import __version__

    store = S.CatalogStore(catalog)
    searches = Searches()

    @contextlib.asynccontextmanager
    async def lifespan(app):
        yield
        for client in list(searches._jobs):  # shutdown: stop every search, drop uploads
            searches.cancel(client)
        store.close()

    app = FastAPI(title="copterlab", version=__version__, lifespan=lifespan,
                  description="The JSON API behind `copterlab serve` (docs/web.md).")
    app.state.store, app.state.searches = store, searches
    _add_error_handlers(app)
    _add_page_and_catalog(app, store, searches, __version__)
    _add_build_routes(app, store)
    _add_search_routes(app, store, searches)
    _add_mission_route(app, store)
    return app


def _add_error_handlers(app: FastAPI) -> None:
    """400 for bad input (one line), 500 for a bug; the upload's size limit."""

    @app.exception_handler(CopterlabError)
    async def _bad_input(request: Request, exc: CopterlabError):
        return _error(400, str(exc))

    @app.exception_handler(RequestValidationError)
    async def _bad_query(request: Request, exc: RequestValidationError):
        parts = []
        for e in exc.errors():
            where = ".".join(str(x) for x in e.get("loc", ())[1:]) or "request"
            got = e.get("input")
            parts.append(f"{where}: {e.get('msg', 'invalid')}"
                         + (f" (got {got!r})" if isinstance(got, str | int | float) else ""))
        return _error(400, "; ".join(parts))

    @app.exception_handler(Exception)
    async def _bug(request: Request, exc: Exception):
        log.exception("internal error on %s", request.url.path)
        return _error(500, f"internal error: {type(exc).__name__}")

    @app.middleware("http")
    async def _upload_size(request: Request, call_next):
        # before the form is parsed (and spooled): a body over the limit is not read at all
        if request.url.path == "/api/catalog/upload":
            length = request.headers.get("content-length", "")
            if not length.isdigit():
                return _error(411, "an upload needs a Content-Length")
            if int(length) > S.MAX_UPLOAD_BYTES + UPLOAD_OVERHEAD_BYTES:
                return _error(413, f"uploaded catalog is {int(length):,} bytes; the limit is "
                                   f"{S.MAX_UPLOAD_BYTES:,}")
        return await call_next(request)


def _add_page_and_catalog(app: FastAPI, store, searches: Searches, version: str) -> None:
    """The page, its static files, the health check and the catalog routes."""
    app.mount("/static", StaticFiles(directory=STATIC), name="static")

    @app.get("/", include_in_schema=False)
    async def page(request: Request):
        response = FileResponse(STATIC / "index.html", media_type="text/html")
        if CLIENT_COOKIE not in request.cookies:
            response.set_cookie(CLIENT_COOKIE, secrets.token_urlsafe(12), httponly=True,
                                samesite="strict")
        response.headers["Cache-Control"] = "no-cache"
        return response

    @app.get("/api/health")
    def health() -> dict:
        return {"ok": True, "version": version, "searches_running": searches.running()}

    @app.get("/api/catalog")
    def catalog_parts(catalog: str | None = None) -> dict:
        """Every part of the catalog (ids, columns with units in their names, a label)."""
        return S.catalog_document(store, catalog)

    @app.post("/api/catalog/upload")
    async def upload(files: Annotated[list[UploadFile], File()]):
        """Check an uploaded catalog as ``copterlab catalog`` does; keep it if valid.

        422 with the problems (file, row, column) when it has any."""
        contents = []
        total = 0
        for f in files:
            data = await f.read(S.MAX_UPLOAD_BYTES + 1 - total)
            total += len(data)
            if total > S.MAX_UPLOAD_BYTES:
                raise CopterlabError(f"uploaded catalog is over the limit of "
                                     f"{S.MAX_UPLOAD_BYTES:,} bytes")
            contents.append((f.filename or "", data))
        summary = await asyncio.to_thread(store.add_upload, contents)
        return JSONResponse(summary, status_code=200 if summary["ok"] else 422)


Build = Annotated[Q.BuildQuery, Depends(Q.build_query)]
Model = Annotated[S.ModelQuery, Depends(Q.model_query)]
Band = Annotated[Q.BandQuery, Depends(Q.band_query)]


def _build_catalog(store, request: Request, q: Q.BuildQuery) -> tuple:
    """The build's ids (checked) and its catalog with the request's custom part values
    (``motor.kv_rpm_per_v=900`` and the like)."""
    ids = q.ids()
    cat = store.get(q.catalog)
    S.check_ids(cat, ids)
    custom = S.parse_custom(dict(request.query_params))
    return ids, S.with_custom_parts(cat, ids, custom)


def _add_build_routes(app: FastAPI, store) -> None:
    """One build: ``/api/evaluate``, ``/api/build`` and ``/api/charts``."""

    @app.get("/api/evaluate")
    def evaluate(request: Request, build: Build, model: Model, band: Band) -> dict:
        """The object ``copterlab evaluate --json`` writes for the same build and options.

        Custom values for a part's columns: ``motor.kv_rpm_per_v=900`` and the like."""
        ids, cat = _build_catalog(store, request, build)
        doc, _ = S.evaluate_document(cat, ids, model, band.band, band.samples)
        return doc

    @app.get("/api/build")
    def build(request: Request, build: Build,
              payload_kg: Annotated[float, Depends(Q.payload_query)], model: Model,
              band: Band) -> dict:
        """What the page's results card shows: ``evaluate`` (the ``/api/evaluate`` object),
        ``parts``, ``at_payload`` (hover with the payload on board), ``remarks``."""
        t0 = time.perf_counter()
        S.finite("payload_kg", payload_kg, 0.0, 1e3)
        ids, cat = _build_catalog(store, request, build)
        doc, perf = S.evaluate_document(cat, ids, model, band.band, band.samples)
        loaded = S.hover_at_payload(cat, perf, payload_kg) if payload_kg > 0 else None
        return S._json_safe({
            "evaluate": doc, "parts": S.parts_document(cat, ids), "at_payload": loaded,
            "remarks": S.remarks(perf, loaded), "lift_ratio": perf.lift_ratio,
            "max_pitch_deg": perf.max_pitch_deg,
            "server_ms": 1000 * (time.perf_counter() - t0)})

    @app.get("/api/charts")
    def charts(request: Request, build: Build, model: Model) -> dict:
        """Endurance against payload, the virtual bench (speed, thrust, current, power, g/W
        per throttle at the battery's voltage) and range against forward speed."""
        from copterlab.design.evaluate import evaluate_build

        ids, cat = _build_catalog(store, request, build)
        perf = evaluate_build(cat, options=model.options(), **ids)
        return S._json_safe(S.charts_document(cat, perf))


def _event(name: str, data) -> str:
    return f"event: {name}\ndata: {json.dumps(data, allow_nan=False)}\n\n"


async def _search_events(job: SearchJob, searches: Searches):
    """The search's server-sent events: progress every :data:`HEARTBEAT_S` (or a
    heartbeat), then the result, the error or ``cancelled``."""
    try:
        last = None
        while not job.finished.is_set():
            now = (job.state, job.done, job.total)
            if now != last:
                yield _event("progress", {"state": job.state, "done": job.done,
                                          "total": job.total})
                last = now
            else:
                yield ": heartbeat\n\n"
            await asyncio.sleep(HEARTBEAT_S)
        if job.state == "done":
            yield _event("progress", {"state": "done", "done": job.total,
                                      "total": job.total})
            yield _event("result", job.result)
        elif job.state == "error":
            yield _event("error", {"error": job.error})
        else:
            yield _event("cancelled", {"done": job.done, "total": job.total})
    finally:  # also when the client went away: its search stops
        job.cancel()
        searches.forget(job)


def _add_search_routes(app: FastAPI, store, searches: Searches) -> None:
    """``/api/search`` (a stream) and ``/api/search/cancel``."""

    @app.get("/api/search")
    async def search(request: Request,
                     params: Annotated[Q.SearchParams, Depends(Q.search_query)],
                     model: Model):
        """The search as server-sent events: ``progress`` ``{"state", "done", "total"}``
        every 0.1 s, then ``result`` (the ``copterlab design --json`` document with the
        top sets), ``cancelled`` or ``error``. One search per client (the page's cookie);
        a new one replaces the old, and a client that leaves stops its search."""
        kwargs = params.query().checked()
        options = model.options()
        cat = await asyncio.to_thread(store.get, params.catalog)
        job = SearchJob(_client_id(request), cat, options, kwargs, searches.run_lock)
        searches.start(job)
        return StreamingResponse(_search_events(job, searches),
                                 media_type="text/event-stream",
                                 headers={"Cache-Control": "no-cache",
                                          "X-Accel-Buffering": "no"})

    @app.post("/api/search/cancel")
    def cancel_search(request: Request) -> dict:
        """Stop this client's running search (its stream then sends ``cancelled``)."""
        return {"cancelled": searches.cancel(_client_id(request))}


def _add_mission_route(app: FastAPI, store) -> None:
    """``/api/mission``."""

    @app.get("/api/mission")
    def mission(request: Request, build: Build,
                mission: Annotated[S.MissionQuery, Depends(Q.mission_query)],
                model: Annotated[S.ModelQuery, Depends(Q.mission_model_query)]) -> dict:
        """Fly the build through a delivery mission (``copterlab mission --json``) with
        thinned time series (path, altitude, voltage, charge, current), and with
        ``vehicles`` > 0 a flight Monte-Carlo of that many perturbed vehicles."""
        ids, cat = _build_catalog(store, request, build)
        return S.mission_document(cat, ids, model, mission)
