"""The tuned FastAPI + scipy service for bench/run: POST /v1/bode written to be fast.

bench/fastapi_plain.py is the service as usually written (pydantic, scipy.signal.freqresp,
FastAPI's default JSON response, no cache), the one the HTTP goal is judged against; this one
shows how far tuning takes FastAPI, and bench/run prints ltid's ratio to it beside, labelled.

It answers the same small requests as ltid's /v1/bode (a "tf" or "ss" system, "w" as an array
or {"start", "stop", "points", "spacing", "units"}) with the same result shape (w, and f for a
grid in Hz; per channel magnitude, magnitude_db, phase_deg unwrapped). It is written to be fast,
to make the comparison fair to it: the raw body is parsed with json (no pydantic model), the
response is serialized once to bytes, and results are kept in an in-process LRU cache keyed by a
SHA-256 of the request with sorted keys (each uvicorn worker has its own), so that repeated
requests are cache hits as they are in ltid. Errors are plain 422 problem objects.

Run: uvicorn --app-dir bench fastapi_ref:app --host 127.0.0.1 --port N --workers W
"""
import collections
import hashlib
import json

import numpy as np
import scipy.signal
from fastapi import FastAPI, Request
from fastapi.responses import Response

app = FastAPI()

CACHE_MAX = 20000
_cache = collections.OrderedDict()


def _grid(spec):
    if isinstance(spec, list):
        return np.asarray(spec, dtype=float)
    start, stop, points = float(spec["start"]), float(spec["stop"]), int(spec["points"])
    scale = 2 * np.pi if spec.get("units") == "Hz" else 1.0
    if spec.get("spacing", "log") == "linear":
        return np.linspace(start, stop, points) * scale
    return np.logspace(np.log10(start), np.log10(stop), points) * scale


def _channels(system, w):
    """Returns a list of (input, output, complex response) for every channel."""
    if "tf" in system:
        tf = system["tf"]
        _, h = scipy.signal.freqs(tf["num"], tf["den"], worN=w)
        return [("u0", "y0", h)]
    ss = system["ss"]
    A = np.asarray(ss["A"], dtype=float)
    B = np.asarray(ss["B"], dtype=float)
    C = np.asarray(ss["C"], dtype=float)
    D = np.asarray(ss.get("D", np.zeros((C.shape[0], B.shape[1]))), dtype=float)
    n = A.shape[0]
    eye = np.eye(n)
    H = np.empty((C.shape[0], B.shape[1], len(w)), dtype=complex)
    for k, wk in enumerate(w):
        H[:, :, k] = C @ np.linalg.solve(1j * wk * eye - A, B) + D
    return [("u%d" % j, "y%d" % i, H[i, j]) for i in range(C.shape[0]) for j in range(B.shape[1])]


def bode(req):
    spec = req.get("w", {"start": 0.1, "stop": 10.0, "points": 200})
    w = _grid(spec)
    out = {"w": w.tolist()}
    if isinstance(spec, dict) and spec.get("units") == "Hz":
        out["f"] = (w / (2 * np.pi)).tolist()
    out["channels"] = []
    for inp, outp, h in _channels(req["system"], w):
        mag = np.abs(h)
        with np.errstate(divide="ignore"):
            mag_db = 20 * np.log10(mag)
        phase = np.degrees(np.unwrap(np.angle(h)))
        out["channels"].append({"input": inp, "output": outp, "magnitude": mag.tolist(),
                                "magnitude_db": mag_db.tolist(), "phase_deg": phase.tolist()})
    return out


@app.post("/v1/bode")
async def bode_route(request: Request):
    raw = await request.body()
    try:
        req = json.loads(raw)
        key = hashlib.sha256(json.dumps(req, sort_keys=True).encode()).hexdigest()
    except ValueError as exc:
        return Response(json.dumps({"status": 400, "title": "Malformed JSON",
                                    "detail": str(exc)}),
                        status_code=400, media_type="application/problem+json")
    body = _cache.get(key)
    if body is not None:
        _cache.move_to_end(key)
        return Response(body, media_type="application/json", headers={"X-Cache": "hit"})
    try:
        body = json.dumps(bode(req)).encode()
    except (KeyError, TypeError, ValueError, np.linalg.LinAlgError) as exc:
        return Response(json.dumps({"status": 422, "title": "Invalid request",
                                    "detail": str(exc)}),
                        status_code=422, media_type="application/problem+json")
    _cache[key] = body
    if len(_cache) > CACHE_MAX:
        _cache.popitem(last=False)
    return Response(body, media_type="application/json", headers={"X-Cache": "miss"})


@app.get("/healthz")
async def healthz():
    return {"status": "ok"}
