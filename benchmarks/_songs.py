"""Songs for the benchmarks: music21 corpus pieces converted to MIDI by music21, or a bundled song
(``bundled:NAME.mid``)."""

from __future__ import annotations

import warnings
from pathlib import Path


def corpus_score(name: str):
    """A corpus piece's score: ``path`` (an opus: its first score) or ``path#k`` (an opus's
    score ``k``, from 0: one tune of a collection such as O'Neill's)."""
    from music21 import corpus, stream

    path, _, k = name.partition("#")
    s = corpus.parse(path)
    if isinstance(s, stream.Opus):
        s = s.scores[int(k) if k else 0]
    return s


def to_midi(name: str, out: Path) -> Path:
    """The MIDI file of ``name``: a bundled song's own path, or a corpus piece written to ``out``
    (:func:`corpus_score`)."""
    if name.startswith("bundled:"):
        from importlib import resources

        return Path(
            str(resources.files("melomotion").joinpath("data", "songs", name.split(":", 1)[1]))
        )
    from music21 import midi

    path = out / (name.replace("/", "_").replace("#", "_") + ".mid")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        s = corpus_score(name)
        mf = midi.translate.streamToMidiFile(s)
        mf.open(str(path), "wb")
        mf.write()
        mf.close()
    return path
