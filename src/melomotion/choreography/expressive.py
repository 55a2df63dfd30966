"""The ``expressive`` preset: a dance mapping beyond the thesis, and the default.

The thesis mapping (one note per beat, |pitch - 60| with no direction, displacements clipped at the
limits, long notes accelerating harder) is kept as the ``thesis`` preset. This one follows what the
thesis's own criteria and audience asked for (thesis 3.1, 6.2): variety, vertical motion on rising
melodies, stops on rests, motion that fits the servo. Its rules, each named in every cue's
``cause.rule``:

1. **events at every melody note the servos can follow**: the melody's monophonic line, keeping a
   note when at least ``MIN_IOI`` (0.12 s) has passed since the last kept one;
2. **direction from the contour**: within its phrase (LBDM; phrases under 8 notes join the one
   before), a note's height is its place between the phrase's lowest and highest pitch, -1..1;
   the up-and-down joints (``positive``: further out; ``negative``, whose home is their upper end:
   nearer home) go high on high notes, so a rising melody moves up and a falling one down;
3. **the sideways joints sway** (``directions: both``): each note sends them to the other side,
   their centre a little toward the contour's height, their peak speed ``0.85 * (0.2 + 0.8 *
   level)`` of the joint's limit, where ``level`` (0..1) is the loudness of the whole texture
   (:func:`melomotion.analysis.dynamics.mean_loudness`, every non-drum track) while the move
   plays, ranked among the piece's notes; a note held longer than a beat keeps the pulse with
   strokes of about a beat (cause ``pulse``), so the motion is as lively as the music is loud;
4. **amplitude from interval and loudness**: ``(0.3 + 0.5 * velocity (normalised over the piece) +
   0.2 * interval / octave) * (0.3 + 0.7 * level)``, grown or shrunk by up to 30 % by the dynamics
   trend of the last notes and the note's own amplitude gradient (thesis eq. 5.12): a crescendo
   grows;
5. **speed and acceleration from loudness and articulation** (Laban Time and Weight): short loud
   notes sudden (high acceleration, the move arrives early and holds), long soft notes sustained
   (the move fills its time); acceleration grows with ``level`` too; **rests stop the motion** at
   the note-off (a hold cue on the pose reached) and, when two beats or longer, the robot pauses
   and then goes home slowly; a melody rest while the other parts play is an **interlude**: their
   top line leads the dance through it;
6. **phrases change the lead**: each LBDM phrase gives full amplitude to one joint group and 45 % to
   the others, the lead passing from group to group;
7. **several tracks**: with a beat track (``--tracks melody=1,beat=2``; default: a drum track, if
   any), its onsets drive small alternating beats of the head and base groups, the melody the rest;
8. **safe poses**: on a robot with an arm model (the KHR-1), a step that would put an arm into
   the torso or hips is shortened until it does not (``cause.collision_avoided``);
9. **servo-aware**: every target is reachable from the previous one within the joint's speed and
   acceleration limits in the time available, or its displacement is scaled down (``cause.scaled``);
   with the show's landing lead each pose then arrives on its note.
"""

from __future__ import annotations

import bisect
import math
from collections import Counter
from dataclasses import asdict, dataclass

from ..analysis import Analysis
from ..analysis.dynamics import texture_curve, texture_loudness
from ..analysis.surfaces import Rest
from ..errors import InputError
from ..gestures.collision import collisions
from ..music.score import Note, Track
from ..robots import Robot
from ..robots.dynamics import fill_speed, move_time, reachable_distance
from .performance import Cue

MIN_IOI = 0.12
LONG_REST_BEATS = 2
ACC_FULL = 50.0
REACH_MARGIN = 0.97
MIN_PHRASE_NOTES = 8
BEAT_S = 0.5  # the beat when the song has no grid
LOUD_RESOLUTION = 0.02  # loudness differences under 2 % of the piece's loudest count as equal
FILL = 0.9  # a sustained move takes this share of its time
ENTRY_S = 0.4  # after silence, the move toward the first note takes at most this long
MIN_STROKE_S = 0.2
SWAY_SPEED = 0.85  # of the joint's speed limit, at the loudest
SWAY_REACH = 0.8  # of the smaller side of the joint's range
SWAY_CENTRE = 0.15  # how far the contour's height moves the sway's centre
HOME_MAX_S = 1.5
HOME_PAUSE_S = 0.25
HOME_SPEED = 0.5


@dataclass(frozen=True, slots=True)
class ExpressivePreset:
    name: str = "expressive"
    min_ioi: float = MIN_IOI
    follower_share: float = 0.45
    beat_amplitude: float = 0.35

    def to_dict(self) -> dict:
        return asdict(self)


def _height(pitch: int, lo: int, hi: int) -> float:
    return 0.0 if hi == lo else 2 * (pitch - lo) / (hi - lo) - 1


def _target(joint, height: float, amp: float) -> float:
    if joint.directions == "both":
        reach = min(joint.max - joint.home, joint.home - joint.min)
        return joint.home + height * amp * reach
    if joint.directions == "positive":
        return joint.home + (0.5 + 0.5 * height) * amp * (joint.max - joint.home)
    return joint.home - (0.5 - 0.5 * height) * amp * (joint.home - joint.min)


def _accel(joint, acc_value: float) -> float:
    return joint.max_accel_dps2 * min(max(acc_value, 1.0), ACC_FULL) / ACC_FULL


def _reachable(robot: Robot, prev: dict, want: dict, dt: float, speed: float, acc: float):
    """Scale each joint's step so it completes in ``dt``; return targets and the smallest scale."""
    out, smallest = {}, 1.0
    for name, v in want.items():
        j = robot.joint(name)
        vmax = min(speed, j.max_speed_dps)
        a = _accel(j, acc)
        step = v - prev[name]
        if move_time(step, vmax, a) <= dt:
            out[name] = v
            continue
        room = reachable_distance(dt, vmax, a) * REACH_MARGIN
        scale = room / abs(step) if step else 1.0
        smallest = min(smallest, scale)
        out[name] = prev[name] + step * scale
    return out, smallest


def _clear(robot: Robot, prev: dict, tg: dict) -> tuple[dict, float]:
    """``tg``, or the largest part of the step from ``prev`` that keeps the arms out of the body
    (the gesture library's collision test); the previous pose is clear by construction."""
    full = {**prev, **tg}
    if not collisions(robot, full):
        return tg, 1.0
    for f in (0.75, 0.5, 0.25, 0.0):
        cand = {k: prev[k] + f * (v - prev[k]) for k, v in tg.items()}
        if not collisions(robot, {**prev, **cand}):
            return cand, f
    return {k: prev[k] for k in tg}, 0.0


def _line(notes, min_ioi: float) -> list[Note]:
    """The melody's top line, thinned to notes at least ``min_ioi`` apart."""
    best: dict[int, Note] = {}
    for n in notes:
        cur = best.get(n.start_tick)
        if cur is None or n.pitch > cur.pitch:
            best[n.start_tick] = n
    out: list[Note] = []
    for t in sorted(best):
        n = best[t]
        if out and n.start_s - out[-1].start_s < min_ioi:
            continue
        out.append(n)
    return out


def _ranks(values: list[float], resolution: float) -> list[float]:
    """Each value's place in the piece, 0..1 (ties share it; values closer than ``resolution``
    of the largest count as equal); 0.5 for all when they are all equal."""
    top = max(values, default=0.0)
    if top <= 0:
        return [0.5] * len(values)
    q = [round(v / (resolution * top)) for v in values]
    order = sorted(set(q))
    if len(order) == 1:
        return [0.5] * len(values)
    below: dict[int, float] = {}
    n, seen = len(q), 0
    counts = Counter(q)
    for v in order:  # average rank of the tied group, scaled to 0..1
        below[v] = (seen + (counts[v] - 1) / 2) / (n - 1)
        seen += counts[v]
    return [below[v] for v in q]


@dataclass(slots=True)
class _Sway:
    """The sideways joints' pulse: strokes from side to side, as fast as the music is loud."""

    joints: list
    side: int = 1

    def stroke(self, seconds: float, level: float, height: float, acc: float) -> dict:
        """Targets for a stroke of ``seconds`` to the other side, its peak speed
        ``SWAY_SPEED * (0.2 + 0.8 * level)`` of each joint's limit, its centre a little toward the
        contour's ``height``, within ``SWAY_REACH`` of the smaller side of the joint's range."""
        self.side = -self.side
        out = {}
        for j in self.joints:
            v = SWAY_SPEED * j.max_speed_dps * (0.2 + 0.8 * level)
            reach = min(j.max - j.home, j.home - j.min)
            centre = j.home + SWAY_CENTRE * height * reach
            half = min(reachable_distance(seconds, v, _accel(j, acc)) / 2, reach * SWAY_REACH)
            half = min(half, reach * (SWAY_REACH + SWAY_CENTRE) - abs(centre - j.home))
            out[j.name] = j.clamp(centre + self.side * max(half, 0.0))
        return out


def _effort(loud: float, legato: float, level: float) -> tuple[float, float]:
    """Laban Time and Weight of a move: ``sudden`` (0..1) from the note's loudness and
    articulation, and the acceleration (ASC16 units), which also grows with the texture's
    ``level``."""
    sudden = 0.6 * loud + 0.4 * (1 - legato)
    return sudden, ACC_FULL * (0.3 + 0.7 * max(sudden, level))


def _speed_for(robot: Robot, prev: dict, want: dict, seconds: float, cap: float, acc: float):
    """The cue speed at which the slowest of its moves takes ``seconds`` (at least 1 deg/s)."""
    need = 1.0
    for name, v in want.items():
        j = robot.joint(name)
        need = max(
            need, fill_speed(v - prev[name], seconds, min(cap, j.max_speed_dps), _accel(j, acc))
        )
    return min(need, cap)


def expressive_cues(
    analysis: Analysis, robot: Robot, preset: ExpressivePreset, beat_track: Track | None = None
) -> list[Cue]:
    joints = robot.dance_joints
    if not joints:
        raise InputError(None, f"robot {robot.name!r} marks no joint for dance (set dance: true)")
    beat_joints = (
        [j for j in joints if j.group in ("head", "base")] if beat_track is not None else []
    )
    melody_joints = [j for j in joints if j not in beat_joints] or joints
    contour_joints = [j for j in melody_joints if j.directions != "both"]
    sway_joints = [j for j in melody_joints if j.directions == "both"]
    if not contour_joints:  # a robot of sideways joints only: they follow the contour
        contour_joints, sway_joints = sway_joints, []
    sway = _Sway(sway_joints)
    groups = list(dict.fromkeys(j.group for j in contour_joints))
    line = _line(analysis.track.notes, preset.min_ioi)
    if not line:
        raise InputError(analysis.source, "the melody has no notes")
    # a melody rest where the other parts play is an interlude: their top line leads through it
    others = [
        n
        for tr in analysis.score.tracks
        if not tr.is_drum
        and tr.index != analysis.track.index
        and (beat_track is None or tr.index != beat_track.index)
        for n in tr.notes
    ]
    rests, interlude = [], set()
    others.sort(key=lambda n: n.start_s)
    other_starts = [n.start_s for n in others]
    for r in (s for s in analysis.segments if isinstance(s, Rest)):
        lo_i = bisect.bisect_left(other_starts, r.start_s - 1e-9)
        hi_i = bisect.bisect_left(other_starts, r.end_s - 1e-9)
        inside = others[lo_i:hi_i]
        fill = _line(inside, preset.min_ioi)
        if fill:
            interlude.update(id(n) for n in fill)
            line.extend(fill)
        else:
            rests.append(r)
    line.sort(key=lambda n: n.start_s)
    vels = [n.velocity for n in line]
    vmin, vmax = min(vels), max(vels)
    # phrases (LBDM) of at least MIN_PHRASE_NOTES notes: shorter ones join the one before
    bounds: list[tuple[float, float]] = []
    count = 0
    for p in analysis.boundaries.phrases:
        n_notes = p.last_note - p.first_note + 1
        if bounds and count < MIN_PHRASE_NOTES:
            bounds[-1] = (bounds[-1][0], p.end_s)
            count += n_notes
        else:
            bounds.append((p.start_s, p.end_s))
            count = n_notes
    if len(bounds) > 1 and count < MIN_PHRASE_NOTES:
        last = bounds.pop()
        bounds[-1] = (bounds[-1][0], last[1])
    bounds = bounds or [(line[0].start_s, line[-1].end_s)]

    bound_ends = [b for _a, b in bounds]

    def phrase_of(t: float) -> int:
        return min(bisect.bisect_left(bound_ends, t - 1e-9), len(bounds) - 1)

    ranges: dict[int, tuple[int, int]] = {}
    for n in line:
        i = phrase_of(n.start_s)
        lo, hi = ranges.get(i, (n.pitch, n.pitch))
        ranges[i] = (min(lo, n.pitch), max(hi, n.pitch))
    # the loudness of the whole texture while the motion toward each note plays, ranked in the piece
    onsets = [n.start_s for n in line]
    curve = texture_curve(analysis.score)
    before = curve.mean([line[0].start_s] + onsets[:-1], onsets)
    # after silence (the start, a rest) the note's own sound: its first half second
    own = curve.mean(
        onsets, [t + min(n.duration_s, BEAT_S) for t, n in zip(onsets, line, strict=True)]
    )
    loud_at = [b if b > 0 else o for b, o in zip(before, own, strict=True)]
    level_of = dict(zip((id(n) for n in line), _ranks(loud_at, LOUD_RESOLUTION), strict=True))
    ranked = sorted(loud_at)

    def _level_between(a: float, b: float) -> float:
        """The loudness from ``a`` to ``b``, placed among the notes' (0..1)."""
        v = curve.mean([a], [b])[0]
        top = ranked[-1] if ranked else 0.0
        if top <= 0 or ranked[0] == ranked[-1]:
            return 0.5
        return bisect.bisect_left(ranked, v * (1 + LOUD_RESOLUTION)) / len(ranked)

    beat_times = [b.t for b in analysis.beats]
    beat_s = (
        (beat_times[-1] - beat_times[0]) / (len(beat_times) - 1) if len(beat_times) > 1 else BEAT_S
    )
    events: list[tuple[float, str, object]] = [(n.start_s, "note", n) for n in line]
    line_starts = [n.start_s for n in line]  # the line is sorted by start
    end_upto: list[float] = []  # the latest note-off among the first k notes
    for n in line:
        end_upto.append(max(end_upto[-1], n.end_s) if end_upto else n.end_s)
    for r in rests:
        k = bisect.bisect_left(line_starts, r.start_s)
        if k:  # the rest is handled at the note-off that starts it
            events.append((end_upto[k - 1], "rest", r))
    events.sort(key=lambda e: (e[0], e[1] != "rest"))
    event_times = [e[0] for e in events]

    pos = dict(robot.home)
    last_t = -1.0
    cues: list[Cue] = []
    prev_pitch = None
    prev_kind = "start"
    height = 0.0
    recent: list[int] = []
    last_note: Note | None = None
    last_acc = ACC_FULL

    def sway_step(seconds: float, level: float, acc: float) -> tuple[dict, float, float]:
        """A sustained stroke of the sideways joints from the pose reached, landing ``seconds``
        later: (targets, speed, scale)."""
        want = sway.stroke(seconds * FILL, level, height, acc)
        sp = _speed_for(robot, pos, want, seconds * FILL, math.inf, acc)
        tg, scale = _reachable(robot, pos, want, seconds, sp, acc)
        tg, _ = _clear(robot, pos, tg)
        return tg, sp, scale

    def pulse(t_end: float, level: float, acc: float) -> None:
        """While a note is held from ``last_t`` to ``t_end``, the sideways joints keep the pulse:
        strokes of about a beat, landing on equal divisions of the time."""
        nonlocal last_t
        span = t_end - last_t
        k = max(1, round(span / beat_s))
        if not sway_joints or k < 2:
            return
        for _ in range(1, k):
            t_k = last_t + span / k
            tg, sp, scale = sway_step(t_k - last_t, level, acc)
            cues.append(
                Cue(
                    t_k,
                    tg,
                    acc,
                    sp,
                    None,
                    {
                        "kind": "pulse",
                        "rule": "held notes keep the pulse",
                        "level": round(level, 4),
                        "scaled": round(scale, 4),
                    },
                )
            )
            pos.update(tg)
            last_t = t_k

    for t, kind, item in events:
        dt = max(t - last_t, 1e-3) if cues else max(t, 1.0)
        if kind == "rest":
            rest = item
            # the note-off before the rest: the held note's pulse ends here and the motion stops
            t_hold = max(t, last_t)
            hold = {j.name: pos[j.name] for j in melody_joints}
            if prev_kind == "note" and sway_joints and t_hold - last_t >= MIN_STROKE_S:
                lv = _level_between(last_t, t_hold)
                pulse(t_hold, lv, 20.0)
                tg, sp_h, _ = sway_step(t_hold - last_t, lv, 20.0)
                hold.update(tg)
            else:
                sp_h = None
            cues.append(
                Cue(
                    t_hold,
                    hold,
                    20.0 if sp_h else None,
                    sp_h,
                    None,
                    {"kind": "rest", "rule": "rests stop the motion", "beats": rest.n_beats},
                )
            )
            pos.update(hold)
            last_t = t_hold
            prev_kind = "rest"
            if rest.n_beats >= LONG_REST_BEATS:
                # a still moment, then home over at most half the rest
                span = min(HOME_MAX_S, rest.duration_s / 2)
                t_home = t_hold + min(HOME_PAUSE_S, rest.duration_s / 4) + span
                home = {j.name: j.home for j in melody_joints}
                speed = _speed_for(
                    robot,
                    pos,
                    home,
                    span,
                    HOME_SPEED * min(j.max_speed_dps for j in melody_joints),
                    20.0,
                )
                tg, scale = _reachable(robot, pos, home, span, speed, 20.0)
                cues.append(
                    Cue(
                        t_home,
                        tg,
                        20.0,
                        speed,
                        None,
                        {
                            "kind": "rest",
                            "rule": "long rests return home",
                            "beats": rest.n_beats,
                            "scaled": round(scale, 4),
                        },
                    )
                )
                pos.update(tg)
                last_t = t_home
            continue
        n: Note = item
        level = level_of[id(n)]
        ph = phrase_of(n.start_s)
        lo, hi = ranges[ph]
        loud = 0.7 if vmax == vmin else (n.velocity - vmin) / (vmax - vmin)
        interval = 0.0 if prev_pitch is None else min(abs(n.pitch - prev_pitch) / 12, 1.0)
        recent = (recent + [n.velocity])[-4:]
        trend = (recent[-1] - recent[0]) / 127 if len(recent) > 1 else 0.0
        grad = (
            max(-1.0, min(1.0, n.release_velocity - n.velocity)) / 127 if n.duration_s > 0 else 0.0
        )
        grow = 1 + max(-0.3, min(0.3, 2.0 * trend + grad))
        amp = max(0.15, min(1.0, (0.3 + 0.5 * loud + 0.2 * interval) * grow))
        amp *= 0.3 + 0.7 * level
        lead = groups[ph % len(groups)]
        j = bisect.bisect_right(event_times, t + 1e-9)
        nxt = event_times[j] if j < len(event_times) else t + n.duration_s
        legato = min(1.0, n.duration_s / max(nxt - t, 1e-3))
        sudden, acc = _effort(loud, legato, level)
        if prev_kind == "note":  # a held note keeps the pulse until the move toward this one
            pulse(t, level, acc)  # the held note's own sound: this note's level
            dt = max(t - last_t, 1e-3)
        # the move fills its time (sustained) or arrives early and holds (sudden); after a rest
        # or at the start it leaves late, so the silence stays still
        window = dt if prev_kind == "note" else min(dt, ENTRY_S)
        window *= 1 - 0.5 * sudden if prev_kind == "note" else 1.0
        height = _height(n.pitch, lo, hi)
        want = {}
        for j in contour_joints:
            share = 1.0 if (j.group == lead or len(groups) == 1) else preset.follower_share
            want[j.name] = j.clamp(_target(j, height, amp * share))
        if sway_joints:
            want.update(sway.stroke(window, level, height, acc))
        cap = min(j.max_speed_dps for j in melody_joints) * (0.4 + 0.6 * max(sudden, level))
        speed = _speed_for(robot, pos, want, window, cap, acc)
        tg, scale = _reachable(robot, pos, want, dt, speed, acc)
        tg, clear = _clear(robot, pos, tg)
        rule = (
            "rising: up"
            if prev_pitch is not None and n.pitch > prev_pitch
            else "falling: down"
            if prev_pitch is not None and n.pitch < prev_pitch
            else "repeated: hold height"
        )
        cues.append(
            Cue(
                t,
                tg,
                acc,
                speed,
                None,
                {
                    "kind": "note",
                    "rule": f"expressive ({rule}; lead {lead})"
                    + (" in an interlude" if id(n) in interlude else ""),
                    "tick": n.start_tick,
                    "pitch": n.pitch,
                    "velocity": n.velocity,
                    "height": round(height, 4),
                    "amplitude": round(amp, 4),
                    "level": round(level, 4),
                    "phrase": ph,
                    "scaled": round(scale, 4),
                },
            )
        )
        pos.update(tg)
        last_t = t
        prev_pitch = n.pitch
        prev_kind = "note"
        last_note, last_acc = n, acc
    # the last note keeps the pulse while it sounds
    if prev_kind == "note" and sway_joints:
        end = last_note.end_s
        pulse(end, _level_between(last_t, end), last_acc)
    if beat_track is not None and beat_joints:
        cues = _merge(cues, _beat_cues(robot, preset, beat_track, beat_joints, cues))
    return cues


def _beat_cues(robot: Robot, preset, beat_track: Track, beat_joints: list, melody: list[Cue]):
    """The beat track's cues: its onsets drive small alternating beats of the head and base
    groups. They are planned apart from the melody's (the two drive different joints), each
    reachable from the beat joints' previous pose, and checked for collisions against the
    melody's pose at that instant."""
    pos = dict(robot.home)
    body = dict(robot.home)  # the melody's pose, followed cue by cue
    times = [c.t for c in melody]
    last_t, out, k_mel = None, [], 0
    for k, n in enumerate(_line(beat_track.notes, max(preset.min_ioi, 0.2))):
        t = n.start_s
        while k_mel < len(melody) and times[k_mel] <= t + 1e-9:
            body.update(melody[k_mel].targets)
            k_mel += 1
        dt = max(t - last_t, 1e-3) if last_t is not None else max(t, 1.0)
        loud = n.velocity / 127
        amp = preset.beat_amplitude * (0.5 + 0.5 * loud)
        want = {j.name: _target(j, 1 if k % 2 == 0 else -1, amp) for j in beat_joints}
        speed = min(j.max_speed_dps for j in beat_joints)
        tg, scale = _reachable(robot, pos, want, dt, speed, 40.0)
        tg, _ = _clear(robot, {**body, **pos}, tg)
        out.append(
            Cue(
                t,
                tg,
                40.0,
                speed,
                None,
                {
                    "kind": "note",
                    "rule": "beat track drives head and base",
                    "tick": n.start_tick,
                    "pitch": n.pitch,
                    "velocity": n.velocity,
                    "scaled": round(scale, 4),
                },
            )
        )
        pos.update(tg)
        last_t = t
    return out


def _merge(melody: list[Cue], beat: list[Cue]) -> list[Cue]:
    """Both streams in time order, one pose per instant: a melody cue and a beat cue at the same
    time become one cue (their joints differ; the faster speed and acceleration of the two)."""
    merged = sorted(melody + beat, key=lambda c: c.t)
    out: list[Cue] = []
    for c in merged:
        if out and abs(c.t - out[-1].t) < 1e-9:
            a = out[-1]
            speeds = [v for v in (a.speed, c.speed) if v is not None]
            accs = [v for v in (a.acceleration, c.acceleration) if v is not None]
            out[-1] = Cue(
                a.t,
                {**a.targets, **c.targets},
                max(accs) if accs else None,
                max(speeds) if speeds else None,
                None,
                {**a.cause, "also": c.cause.get("rule")},
            )
        else:
            out.append(c)
    return out


def modulate_gestures(
    cues: list[Cue], analysis: Analysis, robot: Robot, *, factor: float = 0.1
) -> list[Cue]:
    """The expressive modulation of gestures (scenario and improvise modes): the rules of the
    dance preset applied to pre-programmed strokes that keep their time markers.

    - **amplitude from loudness**: each moving stroke's excursion from home (dance joints only) is
      scaled by ``1 + 5 * factor * (level - 0.5)`` (0.75..1.25 at the default ``factor`` 0.1),
      ``level`` the loudness of the whole texture while the stroke moves, placed among the
      strokes' (0..1), so a crescendo grows the gesture;
    - **speed and acceleration from loudness and articulation** (Laban Time and Weight): short
      loud notes sudden (high acceleration, the stroke arrives early and holds), long soft notes
      sustained (the stroke fills its time);
    - **servo-aware**: a stroke that cannot reach its pose in its time within the joint's limits is
      shortened (``cause.scaled``); blends and rests pass unchanged.
    """
    moving = [k for k, c in enumerate(cues) if c.cause.get("kind") == "gesture" and c.targets]
    if not moving:
        return list(cues)
    starts = [cues[k - 1].t if k else max(cues[k].t - BEAT_S, 0.0) for k in moving]
    ends = [cues[k].t for k in moving]
    loud = texture_loudness(analysis.score, starts, ends)
    levels = dict(zip(moving, _ranks(loud, LOUD_RESOLUTION), strict=True))
    vels = [n.velocity for n in analysis.track.notes] or [64]
    vlo, vhi = min(vels), max(vels)
    by_t = {round(e.t, 6): e for e in analysis.events}
    pos = dict(robot.home)
    out: list[Cue] = []
    last_t = None
    for k, c in enumerate(cues):
        if k not in levels:
            out.append(c)
            pos.update(c.targets)
            last_t = c.t if c.targets else last_t
            continue
        level = levels[k]
        gain = max(0.0, 1 + 5 * factor * (level - 0.5))
        want = {}
        for name, v in c.targets.items():
            j = robot.joint(name)
            want[name] = j.clamp(j.home + (v - j.home) * gain) if j.dance else v
        ev = by_t.get(round(c.t, 6))
        loud_v = 0.7 if ev is None or vhi == vlo else (ev.note.velocity - vlo) / (vhi - vlo)
        nxt = cues[k + 1].t if k + 1 < len(cues) else c.t + BEAT_S
        legato = 1.0 if ev is None else min(1.0, ev.note.duration_s / max(nxt - c.t, 1e-3))
        sudden, acc = _effort(loud_v, legato, level)
        dt = c.t - last_t if last_t is not None else max(c.t, 1.0)
        dt = max(dt, 1e-3)
        cap = min(robot.joint(n).max_speed_dps for n in want)
        speed = _speed_for(robot, pos, want, dt * (1 - 0.5 * sudden), cap, acc)
        tg, scale = _reachable(robot, pos, want, dt, speed, acc)
        tg, _ = _clear(robot, pos, tg)
        out.append(
            Cue(
                c.t,
                tg,
                acc,
                speed,
                c.duration,
                {
                    **c.cause,
                    "modulation": "expressive",
                    "level": round(level, 4),
                    "gain": round(gain, 4),
                    "scaled": round(scale, 4),
                },
            )
        )
        pos.update(tg)
        last_t = c.t
    return out
