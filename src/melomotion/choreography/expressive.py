"""The ``expressive`` preset: a dance mapping beyond the thesis, and the default.

The thesis mapping (one note per beat, |pitch - 60| with no direction, displacements clipped at the
limits, long notes accelerating harder) is kept as the ``thesis`` preset. This one follows what the
thesis's own criteria and audience asked for (thesis 3.1, 6.2): variety, vertical motion on rising
melodies, stops on rests, motion that fits the servo. Its rules, each named in every cue's
``cause.rule`` (a sentence) and ``cause.rule_id`` (a stable identifier, :data:`RULES`); every
tunable is a field of :class:`ExpressivePreset`, and the planner is :class:`_Planner`, one method
per musical event, in ``O(n log n)`` time:

1. **events at every melody note the servos can follow**: the melody's monophonic line, keeping a
   note when at least ``min_ioi`` (0.12 s) has passed since the last kept one;
2. **direction from the contour**: within its phrase (LBDM; phrases under 8 notes join the one
   before), a note's height is its place between the phrase's lowest and highest pitch, -1..1;
   the up-and-down joints (``positive``: further out; ``negative``, whose home is their upper end:
   nearer home) go high on high notes, so a rising melody moves up and a falling one down;
3. **the sideways joints sway** (``directions: both``): each note sends them to the other side,
   their centre a little toward the contour's height, their peak speed ``sway_speed * (q + (1 -
   q) * level ** gamma)`` of the joint's limit (``q`` = ``quiet_share`` 0.1, ``gamma`` =
   ``loudness_gamma`` 1.5), where ``level`` (0..1) is how loud the song *sounds* while the move
   plays: the perceptual model of the synthesised sound
   (:class:`melomotion.analysis.loudness.PerceivedLoudness`: FluidSynth's velocity curve,
   decaying pianos, channels; a recording's own K-weighted level) over at least
   ``loudness_window_s`` (1 s) around the move, placed in the piece's own range (its 5th to 95th
   percentile), so a soft passage looks soft and a loud one lively; a note held longer than a
   beat keeps the pulse with strokes of about a beat (cause ``pulse``);
4. **amplitude from interval and loudness**: ``(0.3 + 0.5 * velocity (normalised over the piece) +
   0.2 * interval / octave) * (q + (1 - q) * level ** gamma)``, grown or shrunk by up to 30 % by
   the dynamics trend of the last notes and the note's own amplitude gradient (thesis eq. 5.12):
   a crescendo grows. Judged by ear (:mod:`melomotion.evaluate.by_ear`,
   ``benchmarks/expression_by_ear.py``), the motion energy follows the sound's level with a mean
   Spearman rho of 0.60 (AL5A) and 0.54 (KHR-1) on 13 corpus songs, the thesis preset 0.11;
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
from dataclasses import asdict, dataclass

from ..analysis import Analysis
from ..analysis.surfaces import Rest
from ..errors import InputError
from ..gestures.collision import collisions
from ..music.score import Note, Track
from ..performance import Cue
from ..robots import Robot
from ..robots.dynamics import ACC_FULL

#: stable identifiers of the rules, written to every cue's ``cause.rule_id`` (``cause.rule`` is
#: the sentence a person reads; tools and tests key on the identifier)
RULES = {
    "note.rising": "rising: up",
    "note.falling": "falling: down",
    "note.repeated": "repeated: hold height",
    "pulse": "held notes keep the pulse",
    "rest.stop": "rests stop the motion",
    "rest.home": "long rests return home",
    "beat": "beat track drives head and base",
}


@dataclass(frozen=True, slots=True)
class ExpressivePreset:
    """Every tunable of the expressive preset (written to the performance's ``parameters``).

    Times are in seconds, shares are fractions of a joint's range or limit, accelerations are
    cue acceleration values (ASC16 units, :data:`melomotion.robots.dynamics.ACC_FULL` = full).
    """

    name: str = "expressive"
    min_ioi: float = 0.12  #: melody notes closer than this to the last kept one are skipped
    follower_share: float = 0.45  #: amplitude of the groups that do not lead the phrase
    beat_amplitude: float = 0.35  #: amplitude of the beat track's head and base strokes
    long_rest_beats: int = 2  #: a rest this long (beats) or longer sends the robot home
    min_phrase_notes: int = 8  #: shorter LBDM phrases join the one before
    beat_s: float = 0.5  #: the beat when the song has no grid
    fill: float = 0.9  #: a sustained move takes this share of its time
    entry_s: float = 0.4  #: after silence, the move toward the first note takes at most this
    min_stroke_s: float = 0.2  #: the shortest sway stroke before a rest
    sway_speed: float = 0.85  #: sway peak speed at the loudest, share of the joint's limit
    sway_reach: float = 0.8  #: sway reach, share of the smaller side of the joint's range
    sway_centre: float = 0.15  #: how far the contour's height moves the sway's centre
    home_max_s: float = 1.5  #: the longest way home in a long rest
    home_pause_s: float = 0.25  #: the still moment before going home
    home_speed: float = 0.5  #: the way home's speed, share of the slowest joint's limit
    rest_acceleration: float = 20.0  #: cue acceleration of stops and the way home
    beat_acceleration: float = 40.0  #: cue acceleration of the beat track's strokes
    beat_min_ioi: float = 0.2  #: beat-track onsets closer than this are skipped
    reach_margin: float = 0.97  #: a scaled step uses this share of the reachable distance
    loudness_window_s: float = 1.0  #: loudness is followed over at least this long a window
    quiet_share: float = 0.1  #: amplitude and sway speed at the quietest, share of the loudest
    loudness_gamma: float = 1.5  #: amplitude and sway speed grow as ``level ** gamma``

    def to_dict(self) -> dict:
        return asdict(self)


DEFAULT = ExpressivePreset()


def _height(pitch: int, lo: int, hi: int) -> float:
    return 0.0 if hi == lo else 2 * (pitch - lo) / (hi - lo) - 1


def _target(joint, height: float, amp: float) -> float:
    if joint.directions == "both":
        reach = min(joint.max - joint.home, joint.home - joint.min)
        return joint.home + height * amp * reach
    if joint.directions == "positive":
        return joint.home + (0.5 + 0.5 * height) * amp * (joint.max - joint.home)
    return joint.home - (0.5 - 0.5 * height) * amp * (joint.home - joint.min)


def _accels(joints: dict, acc_value: float) -> dict:
    """Each joint's ramp (deg/s^2) at the cue acceleration ``acc_value`` (as
    :func:`melomotion.robots.dynamics.accel_dps2`)."""
    m = min(max(acc_value, 1.0), ACC_FULL)
    return {name: j.max_accel_dps2 * m / ACC_FULL for name, j in joints.items()}


def _reachable(
    joints: dict[str, float],
    accs: dict,
    prev: dict,
    want: dict,
    dt: float,
    speed: float,
    margin: float = DEFAULT.reach_margin,
    fits: set | frozenset = frozenset(),
):
    """Scale each joint's step so it completes in ``dt`` (``joints``: each joint's speed limit,
    ``accs``: its ramp; the joints in ``fits`` are known to); return the targets and the
    smallest scale. (:func:`~melomotion.robots.dynamics.move_time` and
    :func:`~melomotion.robots.dynamics.reachable_distance`, inlined: the planner's hot loop.)"""
    out, smallest = {}, 1.0
    for name, v in want.items():
        if name in fits:
            out[name] = v
            continue
        lim = joints[name]
        vmax = speed if speed <= lim else lim
        a = accs[name]
        step = v - prev[name]
        d = abs(step)
        if d == 0:  # move_time 0
            out[name] = v
            continue
        if d >= vmax * vmax / a:
            t_move = d / vmax + vmax / a
        else:
            t_move = 2 * math.sqrt(d / a)
        if t_move <= dt:
            out[name] = v
            continue
        if dt <= 0:
            reach = 0.0
        elif dt >= 2 * vmax / a:
            reach = vmax * (dt - vmax / a)
        else:
            reach = a * (dt / 2) ** 2
        scale = reach * margin / d
        if scale < smallest:
            smallest = scale
        out[name] = prev[name] + step * scale
    return out, smallest


def _step(
    vlim: dict[str, float],
    accs: dict,
    prev: dict,
    want: dict,
    window: float,
    dt: float,
    cap: float,
    margin: float = DEFAULT.reach_margin,
) -> tuple[dict, float, float]:
    """One move of several joints: the cue speed at which the slowest of them takes ``window``
    (at least 1 deg/s, at most ``cap``), and each joint's target, its step scaled down where it
    cannot complete in ``dt`` within the joint's speed (``vlim``) and ramp (``accs``) limits;
    ``(targets, speed, smallest scale)``. A joint whose move fits ``window`` at its own fill
    speed fits ``dt >= window`` at any faster speed, so only the others are checked.
    (:func:`~melomotion.robots.dynamics.fill_speed`, inlined.)"""
    need = 1.0
    fits = set()
    sqrt = math.sqrt
    for name, v in want.items():
        vl = vlim[name]
        c = cap if cap < vl else vl
        d = abs(v - prev[name])
        if d == 0:
            f = 0.0
        elif window <= 0:
            f = c
        else:
            a = accs[name]
            disc = (a * window) ** 2 - 4 * a * d
            if disc < 0:
                f = c
            else:
                f = (a * window - sqrt(disc)) / 2
                if f > c:
                    f = c
        if f < c:
            fits.add(name)
        if f > need:
            need = f
    speed = need if need < cap else cap
    out, smallest = _reachable(
        vlim, accs, prev, want, dt, speed, margin, fits if window <= dt else frozenset()
    )
    return out, speed, smallest


def _clear(robot: Robot, prev: dict, tg: dict) -> tuple[dict, float]:
    """``tg``, or the largest part of the step from ``prev`` that keeps the arms out of the body
    (the gesture library's collision test); the previous pose is clear by construction."""
    if not robot.geometry.get("arms"):  # no arm model: nothing can collide
        return tg, 1.0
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


def _effort(loud: float, legato: float, level: float) -> tuple[float, float]:
    """Laban Time and Weight of a move: ``sudden`` (0..1) from the note's loudness and
    articulation, and the acceleration (ASC16 units), which also grows with the texture's
    ``level``."""
    sudden = 0.6 * loud + 0.4 * (1 - legato)
    return sudden, ACC_FULL * (0.3 + 0.7 * max(sudden, level))


def _phrases(analysis: Analysis, line: list[Note], min_notes: int) -> list[tuple[float, float]]:
    """The LBDM phrases as (start, end) seconds, each of at least ``min_notes`` notes (shorter
    ones join the one before; a short last one joins its predecessor)."""
    bounds: list[tuple[float, float]] = []
    count = 0
    for p in analysis.boundaries.phrases:
        n_notes = p.last_note - p.first_note + 1
        if bounds and count < min_notes:
            bounds[-1] = (bounds[-1][0], p.end_s)
            count += n_notes
        else:
            bounds.append((p.start_s, p.end_s))
            count = n_notes
    if len(bounds) > 1 and count < min_notes:
        last = bounds.pop()
        bounds[-1] = (bounds[-1][0], last[1])
    return bounds or [(line[0].start_s, line[-1].end_s)]


class _Planner:
    """The expressive dance, planned event by event in time order: :meth:`note` for each melody
    (or interlude) note, :meth:`rest` at the note-off before a rest, :meth:`pulse` while a note
    is held, :meth:`end` after the last note. Each keeps the pose reached (``pos``) and the time
    of the last cue (``last_t``); every cue is reachable from the one before."""

    def __init__(self, analysis: Analysis, robot: Robot, preset: ExpressivePreset, beat_track):
        p = self.p = preset
        self.robot = robot
        joints = robot.dance_joints
        if not joints:
            raise InputError(
                None, f"robot {robot.name!r} marks no joint for dance (set dance: true)"
            )
        self.beat_joints = (
            [j for j in joints if j.group in ("head", "base")] if beat_track is not None else []
        )
        self.melody_joints = [j for j in joints if j not in self.beat_joints] or joints
        self.contour = [j for j in self.melody_joints if j.directions != "both"]
        self.sway = [j for j in self.melody_joints if j.directions == "both"]
        if not self.contour:  # a robot of sideways joints only: they follow the contour
            self.contour, self.sway = self.sway, []
        self.by_name = {j.name: j for j in self.melody_joints}
        self.vlim = {j.name: j.max_speed_dps for j in self.melody_joints}
        self.slowest = min(j.max_speed_dps for j in self.melody_joints)
        self.groups = list(dict.fromkeys(j.group for j in self.contour))
        self.side = 1
        # per sway joint: name, home, limits, speed limit, reach (the smaller side of the range),
        # the stroke's largest half, and the room for centre and half together
        self._sway_geometry = [
            (
                j.name,
                j.home,
                j.min,
                j.max,
                j.max_speed_dps,
                (r := min(j.max - j.home, j.home - j.min)),
                r * preset.sway_reach,
                r * (preset.sway_reach + preset.sway_centre),
            )
            for j in self.sway
        ]
        # per contour joint: name, group, direction, home, limits and the reach of _target
        self._contour_geometry = [
            (
                j.name,
                j.group,
                j.directions,
                j.home,
                j.min,
                j.max,
                min(j.max - j.home, j.home - j.min)
                if j.directions == "both"
                else (j.max - j.home if j.directions == "positive" else j.home - j.min),
            )
            for j in self.contour
        ]
        self._ramps = [(name, j.max_accel_dps2) for name, j in self.by_name.items()]
        self._rule_text = {
            (rid, g): f"expressive ({RULES[rid]}; lead {g})"
            for rid in ("note.rising", "note.falling", "note.repeated")
            for g in self.groups
        }
        self._line_and_rests(analysis, beat_track)
        self.bounds = _phrases(analysis, self.line, p.min_phrase_notes)
        self.bound_ends = [b for _a, b in self.bounds]
        self._loudness(analysis)
        beat_times = [b.t for b in analysis.beats]
        self.beat_s = (
            (beat_times[-1] - beat_times[0]) / (len(beat_times) - 1)
            if len(beat_times) > 1
            else p.beat_s
        )
        self._events()
        self.pos = dict(robot.home)
        self.last_t = -1.0
        self.cues: list[Cue] = []
        self.prev_pitch: int | None = None
        self.prev_kind = "start"
        self.height = 0.0
        self.recent: list[int] = []
        self.last_note: Note | None = None
        self.last_acc = ACC_FULL

    # --- what is danced -------------------------------------------------------------------
    def _line_and_rests(self, analysis: Analysis, beat_track) -> None:
        """The melody's line; a melody rest where the other parts play is an interlude whose top
        line joins it; the other rests stay rests."""
        line = _line(analysis.track.notes, self.p.min_ioi)
        if not line:
            raise InputError(analysis.source, "the melody has no notes")
        others = [
            n
            for tr in analysis.score.tracks
            if not tr.is_drum
            and tr.index != analysis.track.index
            and (beat_track is None or tr.index != beat_track.index)
            for n in tr.notes
        ]
        others.sort(key=lambda n: n.start_s)
        other_starts = [n.start_s for n in others]
        self.rests: list[Rest] = []
        self.interlude: set[int] = set()
        for r in (s for s in analysis.segments if isinstance(s, Rest)):
            lo_i = bisect.bisect_left(other_starts, r.start_s - 1e-9)
            hi_i = bisect.bisect_left(other_starts, r.end_s - 1e-9)
            fill = _line(others[lo_i:hi_i], self.p.min_ioi)
            if fill:
                self.interlude.update(id(n) for n in fill)
                line.extend(fill)
            else:
                self.rests.append(r)
        line.sort(key=lambda n: n.start_s)
        self.line = line
        vels = [n.velocity for n in line]
        self.vmin, self.vmax = min(vels), max(vels)

    def phrase_of(self, t: float) -> int:
        return min(bisect.bisect_left(self.bound_ends, t - 1e-9), len(self.bounds) - 1)

    def _accs(self, acc_value: float) -> dict:
        """Each melody joint's ramp (deg/s^2) at the cue acceleration ``acc_value`` (as
        :func:`_accels`)."""
        m = min(max(acc_value, 1.0), ACC_FULL)
        return {name: a * m / ACC_FULL for name, a in self._ramps}

    def _loudness(self, analysis: Analysis) -> None:
        """Each phrase's pitch range, and the loudness (the perceptual model of the sound,
        :class:`melomotion.analysis.loudness.PerceivedLoudness`) while the motion toward each
        note plays, in the piece's own range (0..1)."""
        from ..analysis.loudness import PerceivedLoudness

        line = self.line
        self.ranges: dict[int, tuple[int, int]] = {}
        self.phrase_at: dict[int, int] = {}  # each line note's phrase (by id)
        for n in line:
            self.phrase_at[id(n)] = i = self.phrase_of(n.start_s)
            lo, hi = self.ranges.get(i, (n.pitch, n.pitch))
            self.ranges[i] = (min(lo, n.pitch), max(hi, n.pitch))
        self.loud = PerceivedLoudness(analysis.score)
        prev = None
        w = self.p.loudness_window_s
        sounding_until = -math.inf
        windows = []  # the window each note's level is heard over
        for n in line:
            if prev is not None and n.start_s - sounding_until < self.p.beat_s:
                windows.append(self._window(prev, n.start_s))
            else:  # after silence (the start, a rest): the note's own sound
                windows.append((n.start_s, n.start_s + w))
            prev = n.start_s
            sounding_until = max(sounding_until, n.end_s)
        levels = self.loud.levels_between(windows)
        self.level_of = {id(n): v for n, v in zip(line, levels, strict=True)}

    def level_between(self, a: float, b: float) -> float:
        """The loudness of the sound while a move from ``a`` to ``b`` plays, 0..1 in the piece's
        range: over at least ``loudness_window_s`` around the move (the scale at which people
        follow loudness), so a single note's attack does not jolt the motion."""
        return self.loud.level_between(*self._window(a, b))

    def _window(self, a: float, b: float) -> tuple[float, float]:
        w = self.p.loudness_window_s
        mid = (a + b) / 2
        half = max((b - a) / 2, w / 2)
        return mid - half, mid + half

    def _events(self) -> None:
        """Notes at their onsets, rests at the note-off that starts them, in time order (a rest
        before a note at the same instant)."""
        line = self.line
        events: list[tuple[float, str, object]] = [(n.start_s, "note", n) for n in line]
        line_starts = [n.start_s for n in line]
        end_upto: list[float] = []  # the latest note-off among the first k notes
        for n in line:
            end_upto.append(max(end_upto[-1], n.end_s) if end_upto else n.end_s)
        for r in self.rests:
            k = bisect.bisect_left(line_starts, r.start_s)
            if k:
                events.append((end_upto[k - 1], "rest", r))
        events.sort(key=lambda e: (e[0], e[1] != "rest"))
        self.events = events
        self.event_times = [e[0] for e in events]

    # --- motion helpers ---------------------------------------------------------------------
    def _add(self, t: float, tg: dict, acc, speed, rule_id: str, **cause) -> None:
        rule = cause.pop("rule", None) or RULES[rule_id]
        kind = cause.pop("kind")
        self.cues.append(
            Cue(t, tg, acc, speed, None, {"kind": kind, "rule": rule, "rule_id": rule_id, **cause})
        )
        self.pos.update(tg)
        self.last_t = t

    def stroke(
        self, seconds: float, level: float, height: float, accs: dict, gain: float | None = None
    ) -> dict:
        """Sway targets for a stroke of ``seconds`` to the other side, its peak speed
        ``sway_speed * gain`` of each joint's limit (``gain``: ``q + (1 - q) * level ** gamma``,
        as the amplitude's), its centre a little toward the contour's ``height``, within
        ``sway_reach`` of the smaller side of the range. (The reachable distance of
        :func:`~melomotion.robots.dynamics.reachable_distance`, inlined.)"""
        p = self.p
        self.side = side = -self.side
        if gain is None:
            gain = p.quiet_share + (1 - p.quiet_share) * level**p.loudness_gamma
        out = {}
        centre_share, speed_share = p.sway_centre, p.sway_speed
        for name, home, lo, hi, vlim, reach, far, room in self._sway_geometry:
            centre = home + centre_share * height * reach
            speed = speed_share * vlim * gain
            a = accs[name]
            if seconds <= 0:
                half = 0.0
            elif seconds >= 2 * speed / a:
                half = speed * (seconds - speed / a) / 2
            else:
                half = a * (seconds / 2) ** 2 / 2
            if far < half:
                half = far
            left = room - abs(centre - home)
            if left < half:
                half = left
            v = centre + side * (0.0 if half < 0.0 else half)
            out[name] = min(max(v, lo), hi)
        return out

    def sway_step(self, seconds: float, level: float, acc: float) -> tuple[dict, float, float]:
        """A sustained stroke of the sideways joints from the pose reached, landing ``seconds``
        later: (targets, speed, scale)."""
        accs = self._accs(acc)
        want = self.stroke(seconds * self.p.fill, level, self.height, accs)
        tg, sp, scale = _step(
            self.vlim,
            accs,
            self.pos,
            want,
            seconds * self.p.fill,
            seconds,
            math.inf,
            self.p.reach_margin,
        )
        tg, _ = _clear(self.robot, self.pos, tg)
        return tg, sp, scale

    # --- the events ---------------------------------------------------------------------
    def pulse(self, t_end: float, level: float, acc: float) -> None:
        """While a note is held from ``last_t`` to ``t_end``, the sideways joints keep the pulse:
        strokes of about a beat, landing on equal divisions of the time."""
        span = t_end - self.last_t
        k = max(1, round(span / self.beat_s))
        if not self.sway or k < 2:
            return
        for _ in range(1, k):
            t_k = self.last_t + span / k
            tg, sp, scale = self.sway_step(t_k - self.last_t, level, acc)
            self._add(
                t_k,
                tg,
                acc,
                sp,
                "pulse",
                kind="pulse",
                level=round(level, 4),
                scaled=round(scale, 4),
            )

    def rest(self, t: float, rest: Rest) -> None:
        """The note-off before a rest: the held note's pulse ends and the motion stops (a hold
        cue on the pose reached); a long rest then pauses and goes home slowly."""
        p = self.p
        t_hold = max(t, self.last_t)
        hold = {j.name: self.pos[j.name] for j in self.melody_joints}
        acc_r = p.rest_acceleration
        if self.prev_kind == "note" and self.sway and t_hold - self.last_t >= p.min_stroke_s:
            lv = self.level_between(self.last_t, t_hold)
            self.pulse(t_hold, lv, acc_r)
            tg, sp_h, _ = self.sway_step(t_hold - self.last_t, lv, acc_r)
            hold.update(tg)
        else:
            sp_h = None
        self._add(
            t_hold,
            hold,
            acc_r if sp_h else None,
            sp_h,
            "rest.stop",
            kind="rest",
            beats=rest.n_beats,
        )
        self.prev_kind = "rest"
        if rest.n_beats < p.long_rest_beats:
            return
        span = min(p.home_max_s, rest.duration_s / 2)
        t_home = t_hold + min(p.home_pause_s, rest.duration_s / 4) + span
        home = {j.name: j.home for j in self.melody_joints}
        accs = self._accs(acc_r)
        tg, speed, scale = _step(
            self.vlim, accs, self.pos, home, span, span, p.home_speed * self.slowest, p.reach_margin
        )
        self._add(
            t_home,
            tg,
            acc_r,
            speed,
            "rest.home",
            kind="rest",
            beats=rest.n_beats,
            scaled=round(scale, 4),
        )

    def note(self, t: float, n: Note) -> None:
        """A melody note: height from the contour, amplitude from interval and loudness, speed
        and acceleration from loudness and articulation, the lead from the phrase."""
        p = self.p
        prev_kind, last_t, pos = self.prev_kind, self.last_t, self.pos
        dt = max(t - last_t, 1e-3) if self.cues else max(t, 1.0)
        key = id(n)
        level = self.level_of[key]
        ph = self.phrase_at[key]
        lo, hi = self.ranges[ph]
        vmin, vmax, prev_pitch = self.vmin, self.vmax, self.prev_pitch
        pitch, velocity, duration = n.pitch, n.velocity, n.duration_s
        loud = 0.7 if vmax == vmin else (velocity - vmin) / (vmax - vmin)
        interval = 0.0 if prev_pitch is None else min(abs(pitch - prev_pitch) / 12, 1.0)
        recent = self.recent
        recent.append(velocity)
        if len(recent) > 4:
            del recent[0]
        trend = (recent[-1] - recent[0]) / 127 if len(recent) > 1 else 0.0
        grad = max(-1.0, min(1.0, n.release_velocity - velocity)) / 127 if duration > 0 else 0.0
        grow = 1 + max(-0.3, min(0.3, 2.0 * trend + grad))
        amp = max(0.15, min(1.0, (0.3 + 0.5 * loud + 0.2 * interval) * grow))
        gain = p.quiet_share + (1 - p.quiet_share) * level**p.loudness_gamma
        amp *= gain
        groups = self.groups
        lead = groups[ph % len(groups)]
        times = self.event_times
        j = bisect.bisect_right(times, t + 1e-9)
        nxt = times[j] if j < len(times) else t + duration
        legato = min(1.0, duration / max(nxt - t, 1e-3))
        sudden, acc = _effort(loud, legato, level)
        if prev_kind == "note":  # a held note keeps the pulse until the move toward this one
            if self.sway and round((t - last_t) / self.beat_s) >= 2:
                self.pulse(t, level, acc)  # the held note's own sound: this note's level
                last_t = self.last_t
            dt = max(t - last_t, 1e-3)
            # the move fills its time (sustained) or arrives early and holds (sudden)
            window = dt * (1 - 0.5 * sudden)
        else:  # after a rest or at the start it leaves late, so the silence stays still
            window = min(dt, p.entry_s)
        self.height = height = _height(pitch, lo, hi)
        accs = self._accs(acc)
        want = {}
        step = 0 if prev_pitch is None else (pitch > prev_pitch) - (pitch < prev_pitch)
        one_group = len(groups) == 1
        follower = amp * p.follower_share
        for name, group, directions, home, jlo, jhi, reach in self._contour_geometry:
            a_j = amp if (group == lead or one_group) else follower
            # _target, then the joint's limits
            if directions == "both":
                v = home + height * a_j * reach
            elif directions == "positive":
                v = home + (0.5 + 0.5 * height) * a_j * reach
            else:
                v = home - (0.5 - 0.5 * height) * a_j * reach
            v = min(max(v, jlo), jhi)
            # a rising note never moves a contour joint down, a falling one never up (higher
            # notes are larger angles): a change of loudness shrinks or grows the motion, it
            # does not turn it round
            if step > 0:
                v = max(v, pos[name])
            elif step < 0:
                v = min(v, pos[name])
            want[name] = v
        if self.sway:
            want.update(self.stroke(window, level, height, accs, gain))
        cap = self.slowest * (0.4 + 0.6 * max(sudden, level))
        tg, speed, scale = _step(self.vlim, accs, pos, want, window, dt, cap, p.reach_margin)
        tg, _ = _clear(self.robot, pos, tg)
        rid = "note.repeated" if step == 0 else ("note.rising" if step > 0 else "note.falling")
        rule = self._rule_text[rid, lead]
        if key in self.interlude:
            rule += " in an interlude"
        cause = {
            "kind": "note",
            "rule": rule,
            "rule_id": rid,
            "tick": n.start_tick,
            "pitch": pitch,
            "velocity": velocity,
            "height": round(height, 4),
            "amplitude": round(amp, 4),
            "level": round(level, 4),
            "phrase": ph,
            "scaled": round(scale, 4),
        }
        self.cues.append(Cue(t, tg, acc, speed, None, cause))
        pos.update(tg)
        self.last_t = t
        self.prev_pitch = pitch
        self.prev_kind = "note"
        self.last_note, self.last_acc = n, acc

    def end(self) -> None:
        """The last note keeps the pulse while it sounds."""
        if self.prev_kind == "note" and self.sway and self.last_note is not None:
            end = self.last_note.end_s
            self.pulse(end, self.level_between(self.last_t, end), self.last_acc)

    def plan(self) -> list[Cue]:
        for t, _kind, item in self.events:
            if isinstance(item, Rest):
                self.rest(t, item)
            elif isinstance(item, Note):
                self.note(t, item)
        self.end()
        return self.cues


def expressive_cues(
    analysis: Analysis, robot: Robot, preset: ExpressivePreset, beat_track: Track | None = None
) -> list[Cue]:
    """The expressive preset's cues for ``analysis`` on ``robot`` (the rules above); with a
    ``beat_track``, its onsets drive the head and base groups."""
    planner = _Planner(analysis, robot, preset, beat_track)
    cues = planner.plan()
    if beat_track is not None and planner.beat_joints:
        cues = _merge(cues, _beat_cues(robot, preset, beat_track, planner.beat_joints, cues))
    return cues


def _beat_cues(robot: Robot, preset, beat_track: Track, beat_joints: list, melody: list[Cue]):
    """The beat track's cues: its onsets drive small alternating beats of the head and base
    groups. They are planned apart from the melody's (the two drive different joints), each
    reachable from the beat joints' previous pose, and checked for collisions against the
    melody's pose at that instant."""
    pos = dict(robot.home)
    body = dict(robot.home)  # the melody's pose, followed cue by cue
    times = [c.t for c in melody]
    by_name = {j.name: j for j in beat_joints}
    vlim = {j.name: j.max_speed_dps for j in beat_joints}
    acc = preset.beat_acceleration
    accs = _accels(by_name, acc)
    last_t, out, k_mel = None, [], 0
    for k, n in enumerate(_line(beat_track.notes, max(preset.min_ioi, preset.beat_min_ioi))):
        t = n.start_s
        while k_mel < len(melody) and times[k_mel] <= t + 1e-9:
            body.update(melody[k_mel].targets)
            k_mel += 1
        dt = max(t - last_t, 1e-3) if last_t is not None else max(t, 1.0)
        loud = n.velocity / 127
        amp = preset.beat_amplitude * (0.5 + 0.5 * loud)
        want = {j.name: _target(j, 1 if k % 2 == 0 else -1, amp) for j in beat_joints}
        speed = min(j.max_speed_dps for j in beat_joints)
        tg, scale = _reachable(vlim, accs, pos, want, dt, speed, preset.reach_margin)
        tg, _ = _clear(robot, {**body, **pos}, tg)
        out.append(
            Cue(
                t,
                tg,
                acc,
                speed,
                None,
                {
                    "kind": "note",
                    "rule": RULES["beat"],
                    "rule_id": "beat",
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
      ``level`` how loud the song sounds while the stroke moves (at least 1 s around it), in the
      piece's own range (0..1, :class:`melomotion.analysis.loudness.PerceivedLoudness`), so a
      crescendo grows the gesture;
    - **speed and acceleration from loudness and articulation** (Laban Time and Weight): short
      loud notes sudden (high acceleration, the stroke arrives early and holds), long soft notes
      sustained (the stroke fills its time);
    - **servo-aware**: a stroke that cannot reach its pose in its time within the joint's limits is
      shortened (``cause.scaled``); blends and rests pass unchanged.
    """
    moving = [k for k, c in enumerate(cues) if c.cause.get("kind") == "gesture" and c.targets]
    if not moving:
        return list(cues)
    starts = [cues[k - 1].t if k else max(cues[k].t - DEFAULT.beat_s, 0.0) for k in moving]
    ends = [cues[k].t for k in moving]
    from ..analysis.loudness import PerceivedLoudness

    heard = PerceivedLoudness(analysis.score)
    w = DEFAULT.loudness_window_s
    levels = {
        k: heard.level_between(min(a, (a + b - w) / 2), max(b, (a + b + w) / 2))
        for k, a, b in zip(moving, starts, ends, strict=True)
    }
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
        nxt = cues[k + 1].t if k + 1 < len(cues) else c.t + DEFAULT.beat_s
        legato = 1.0 if ev is None else min(1.0, ev.note.duration_s / max(nxt - c.t, 1e-3))
        sudden, acc = _effort(loud_v, legato, level)
        dt = c.t - last_t if last_t is not None else max(c.t, 1.0)
        dt = max(dt, 1e-3)
        joints = {n: robot.joint(n) for n in want}
        accs = _accels(joints, acc)
        vlim = {n: j.max_speed_dps for n, j in joints.items()}
        cap = min(vlim.values())
        tg, speed, scale = _step(vlim, accs, pos, want, dt * (1 - 0.5 * sudden), dt, cap)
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
