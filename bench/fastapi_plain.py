"""The plain FastAPI + scipy service for bench/run: POST /v1/bode as a user writes it from the
FastAPI and scipy documentation.

This is the service the benchmark goal is calibrated on ("a FastAPI + scipy service doing the
same"). Nothing in it is tuned: the request is a pydantic model (FastAPI parses and validates
the body into it, and answers 422 with FastAPI's own error layout when it does not fit), the
response is computed with scipy.signal.freqresp on a scipy.signal.lti system (TransferFunction
for "tf", one StateSpace per input/output pair for "ss", since scipy's frequency responses are
SISO only), and the result is a plain dict returned to FastAPI's default JSON response
(jsonable_encoder, then json.dumps). The route is a plain `def`, as FastAPI's documentation
advises for code that calls blocking libraries such as scipy: FastAPI runs it in its thread
pool. It keeps no cache of its own (a plain service has none): every request is computed.
bench/fastapi_ref.py is the tuned counterpart (raw json, bytes responses, an LRU cache).

Requests and results have the shape of ltid's /v1/bode: "system" is {"tf": {"num", "den"}} or
{"ss": {"A", "B", "C", "D"}}; "w" is an array in rad/s or {"start", "stop", "points" (500),
"spacing": "log"|"linear", "units": "rad/s"|"Hz"} (Hz: the grid is read in Hz and the result
has "f" in Hz beside "w" in rad/s), or omitted (500 log-spaced points from a decade below the
smallest to a decade above the largest nonzero pole or zero magnitude). The result is
{"w", ["f",] "channels": [{"input", "output", "magnitude", "magnitude_db", "phase_deg"}]},
channels output by output, input by input; a value that is not finite is null (a pole on the
grid: then, as with scipy.signal.bode, the unwrapped phase is NaN from there on). The phase is
numpy's unwrap of the angle from the first frequency on (as scipy.signal.bode), which can sit a
multiple of 360 degrees away from ltid's (ltid starts on the branch of the low-frequency
asymptote: 1/s^3 is -270 there, +90 here); magnitudes and the phase of systems whose response
starts within (-180, 180] agree with ltid to rounding.

Run (bench/run does): uvicorn --app-dir bench fastapi_plain:app --workers 2
"""
from typing import List, Literal, Optional, Union

import numpy as np
import scipy.signal
from fastapi import FastAPI
from pydantic import BaseModel, root_validator, validator

app = FastAPI(title="bode (plain FastAPI + scipy)")


class TransferFunction(BaseModel):
    num: List[float]
    den: List[float]


class StateSpace(BaseModel):
    A: List[List[float]]
    B: List[List[float]]
    C: List[List[float]]
    D: Optional[List[List[float]]] = None


class System(BaseModel):
    tf: Optional[TransferFunction] = None
    ss: Optional[StateSpace] = None

    @root_validator
    def exactly_one(cls, values):
        if (values.get("tf") is None) == (values.get("ss") is None):
            raise ValueError("give exactly one of tf and ss")
        return values


class Grid(BaseModel):
    start: float
    stop: float
    points: int = 500
    spacing: Literal["log", "linear"] = "log"
    units: Literal["rad/s", "Hz"] = "rad/s"

    @validator("points")
    def positive(cls, v):
        if v < 1:
            raise ValueError("points must be at least 1")
        return v


class BodeRequest(BaseModel):
    system: System
    w: Union[List[float], Grid, None] = None


def channels(system: System):
    """(input name, output name, scipy lti) for every channel, output by output."""
    if system.tf is not None:
        return [("u0", "y0", scipy.signal.TransferFunction(system.tf.num, system.tf.den))]
    ss = system.ss
    A, B, C = np.array(ss.A, dtype=float), np.array(ss.B, dtype=float), np.array(ss.C, dtype=float)
    D = np.array(ss.D, dtype=float) if ss.D is not None else np.zeros((C.shape[0], B.shape[1]))
    return [("u%d" % j, "y%d" % i,
             scipy.signal.StateSpace(A, B[:, [j]], C[[i], :], D[[i]][:, [j]]))
            for i in range(C.shape[0]) for j in range(B.shape[1])]


def frequencies(w, chans):
    """(w in rad/s, f in Hz or None) for the request's "w"."""
    if isinstance(w, list):
        return np.array(w, dtype=float), None
    if w is None:
        roots = np.concatenate([np.atleast_1d(sys.poles) for _, _, sys in chans[:1]] +
                               [np.atleast_1d(sys.zeros) for _, _, sys in chans])
        mags = np.abs(roots)
        mags = mags[mags > 1e-12 * max(1.0, mags.max(initial=0.0))]
        lo, hi = (np.log10(mags.min()) - 1, np.log10(mags.max()) + 1) if mags.size else (-1, 1)
        return np.logspace(lo, hi, 500), None
    if w.spacing == "log":
        grid = np.logspace(np.log10(w.start), np.log10(w.stop), w.points)
    else:
        grid = np.linspace(w.start, w.stop, w.points)
    if w.units == "Hz":
        return 2 * np.pi * grid, grid
    return grid, None


def as_list(x):
    """x as a list of floats, with None where x is not finite (JSON has no inf or nan)."""
    if np.isfinite(x).all():
        return x.tolist()
    return [v if np.isfinite(v) else None for v in x.tolist()]


@app.post("/v1/bode")
def bode(req: BodeRequest):
    chans = channels(req.system)
    w, f = frequencies(req.w, chans)
    result = {"w": w.tolist()}
    if f is not None:
        result["f"] = f.tolist()
    result["channels"] = []
    for inp, out, sys in chans:
        _, h = scipy.signal.freqresp(sys, w=w)
        magnitude = np.abs(h)
        with np.errstate(divide="ignore"):
            magnitude_db = 20 * np.log10(magnitude)
        phase_deg = np.degrees(np.unwrap(np.angle(h)))
        result["channels"].append({"input": inp, "output": out,
                                   "magnitude": as_list(magnitude),
                                   "magnitude_db": as_list(magnitude_db),
                                   "phase_deg": as_list(phase_deg)})
    return result


@app.get("/healthz")
def healthz():
    return {"status": "ok"}
