"""Live listening: where the robot's moves land against the music's beats, next to offline.

Each clip is streamed through ``melomotion listen``'s code path (:func:`melomotion.live.listen.
listen_file`, on the clip's own clock) into an SSC-32 driver whose wire is the SSC-32 emulator; the
emulator's decoded group moves go through the servo model (:func:`melomotion.motion.follow`: each
joint's speed and acceleration limits, from the bytes' transmit time and the robot's latency on)
to give each move's landing.

Reference beats: for renders of corpus pieces, the beats the score's bars name (a quarter in 4/4,
a dotted quarter in 6/8), each bar's counted from its own downbeat and a pickup's from its
missing one (``audio_accuracy.bar_beats``: where a tune's bars do not add up, at a repeat after a
short last bar, a grid counted on from the first bar drifts off the notes; until December 2026
the benchmark counted so, and scored ten tunes against beats an eighth or a sixteenth off the
music from their repeat on); for the bundled song, its MIDI file's time signatures
(``audio_accuracy.meter_beats``); for real clips, the annotators' beats, and where a clip has
only notes annotated (the solo singing, two annotators), their onsets: each landing against its
nearest onset, at no other level, next to what landings at random times would score and to two
ceilings on the same terms (:func:`ceilings`): the other annotator's onsets as landings, and the
best steady beat grid chosen in hindsight. Per clip, after an 8 s warm-up (the whole clip when
it is shorter, marked):

- live: mean absolute and p95 asynchrony of the landings to the nearest reference beat, twice:
  at the annotated level, and at the metrical level the robot keeps (the annotated beats, their
  halves or thirds, or every second or third beat in its best phase: the grid whose median
  interval is nearest the landings'; the usual "allowed metrical levels" of beat-tracking
  evaluation, without allowing the off-beat). A robot that dances the eighths of a slow
  movement lands on the music, and is judged against the eighths;
- the share of reference beats (at that level) with a landing within 70 ms (a clip meets the
  30 / 60 ms target only where it is at least ``MIN_HIT``: a robot that seldom moves lands
  close on the few beats it takes), and after a tempo change how many beats pass before 8
  beats in a row have a landing within 60 ms;
- offline, in the same run: the neural analyzer's tracked beats against the same reference,
  each at its own level (what a prepared performance lands on);
- the beat's contrast in the audio, measured with nothing of melomotion's: librosa's SuperFlux
  onset strength at the reference beats over its mean (1.0: the audio has no more onset at the
  beats than between them; no tracker, live or offline, can then find them), and the share of
  the time the robot had the beat lost (swaying, no moves on beats);
- CPU: the process CPU time per second of audio (one core = 1.0), and for the whole of a
  5-minute render.

Renders with tempo changes: a corpus piece with its tempo raised by 10 % half-way (a set_tempo event
written into the MIDI file) and rendered with FluidSynth. The pieces after the first seven were
added after the live path was built and are not used to tune it (``--set tuned`` or ``--set
held-out`` runs one group); the next ten (``--set fresh``) after the long notes' accent was chosen,
to measure it on tunes no setting had seen (ten: six, then four more); the next fifty-one (``--set
dotted``) to judge the regular long notes' accent and the runs of them on dotted hornpipes none of
their settings had seen (they have seen them since: ``DOTTED``); the next twenty (``--set dances``),
clogs and strathspeys, to judge the short note's penalty, the salience of regular long notes and the
pulse's tempo, chosen on all the clips before them; the next twelve (``--set later-dances``), more
clogs and strathspeys, to judge the long note that is longer than the one before it, chosen on the
clips before them; the next twenty (``--set next-dances``), more clogs and strathspeys, to judge the
tempo heard in the intervals between onsets, chosen on the clips before them; the last ten (``--set
last-dances``), the corpus's last clogs and strathspeys by that rule, and the next twenty again with
their tempo lowered by 10 %, not raised (``--set slower``), to judge the beat placed where the pairs
of onsets fall, chosen on the clips before them; the twenty reels and jigs (``--set reels-jigs``),
the first of each in the corpus's order, to judge the held note's rule on dance families nothing had
been chosen on (the metre's long notes were later built on its jigs: seen); and their ten jigs again
at a dance's tempo, a dotted quarter at 116 (``--set jigs-at-dance-tempo``; music21 writes them at
80), on which the compound meter's rule was chosen; the next ten jigs at 116 (``--set next-jigs``),
to judge that rule, on which its hold was then changed; and the ten after those (``--set
later-jigs``), run once with the rule as it stood, chosen on nothing (its reseed's share was later
chosen on all thirty: seen); the ten after those (``--set new-jigs``) and ten tunes in three-four
from O'Neill's 1850 at 150 quarters a minute (``--set triple``: running eighths with a long note a
bar, the check on every compound-meter rule), added to judge a rule for a jig heard at two eighths
that did not land: chosen on nothing; and twenty of O'Neill's 1850 dances (``--set oneills-dances``:
ten reels in 2/2, ten hornpipes), added to judge the long notes regular four beats apart: chosen on
nothing.

    python benchmarks/live_timing.py
        [--set all|tuned|held-out|fresh|dotted|dances|later-dances|next-dances|last-dances|
         slower|reels-jigs|jigs-at-dance-tempo|next-jigs|later-jigs|new-jigs|triple|
         oneills-dances]
        [--no-five-minutes] [--no-warm-up] [--paced] [--jobs N] [--clip NAME]
        [--tempo-given | --tapped | --tapped-along | --counted-in | --counted-in-taps |
         --after-silence S] [--block-ms MS] [--gain-db G] [--auto-gain]
        [--room RT60 [--room-drr DB] [--room-snr DB]]
        [--controller ssc32|asc16|rcb1|maestro|dynamixel]

``--jobs 2`` runs the renders in two processes (about half the wall time on this machine; every
figure but the x-real-time column is the same as with one: the tracker is deterministic and each
clip's CPU is its own process's); the real clips and the CPU clip then run alone. ``--clip``
runs only the renders whose corpus name contains ``NAME``, to look at one tune.
``--tempo-given`` gives the live path each render's first tempo, as a user who knows the tune gives
it with ``melomotion listen --tempo``: the score's beat by octaves into ``TAPPED_BPM``, 80-160, where
a listener taps (the offline column is as without it). ``--tapped`` instead has an operator tap
along (``melomotion listen --tap``): each render's second to fifth beats at that level, each tap off
by a normal error of ``TAP_ERROR_S`` (20 ms; seeded by the clip's name, so a run repeats);
``--tapped-along``, every beat from the second on, as an operator conducts music whose beat the
sound does not mark, keeping time as people do (:func:`keeping_time`: each tap corrected by the
last one's asynchrony in phase and period, so after a tempo change the taps come late for some
beats; until December 2026 they followed it at once, as no operator does, and every tap moved
the tracker's posterior: with this operator that met on 154 renders, not 207); ``--counted-in``,
four beats at the render's first tempo tapped in a silence before it (a band leader's count-in:
the clip is the silence, then the render) and the clip scored from its first note, with no
warm-up; the listener is told the count (``listen --count-in 4``), so its move on the beat
after the count lands as the music comes in (``--counted-in-taps``: the same taps without it,
no move on the music's first beat, as until December 2026). Where the beat a listener taps is slower than ``TAPPED_BPM``, its halves are tapped,
and in a compound meter its thirds (a slow 6/8's eighths: until December 2026 its halves, which
no note marks).
``--after-silence S`` puts S s of silence before each render, as a show's song comes after a
pause, and scores it from the music's start plus the warm-up (the renders alone start at once,
so a silence's effect on the tracker was never measured: until December 2026 it left the
slowest tempi likeliest); with ``--no-warm-up``, from the music's start: the first seconds
after a silence, set beside ``--no-warm-up`` alone. ``--block-ms MS`` hears each clip in blocks of MS ms (default 10), as
a sound card gives them (``listen --device`` takes the host's blocks). ``--gain-db G`` changes
every clip's level by G dB before either path hears it, as a sound card's input gain does (the
renders are at -33 to -45 dBFS RMS, FluidSynth's default gain; mastered music is at -8 to -14): a
clip that would clip stops the run. ``--auto-gain`` has the live path hear every clip at one
level (``listen --auto-gain``). ``--room RT60`` has both paths hear every clip as a microphone
in a hall does (:func:`through_room`): reverberation falling 60 dB in RT60 s, ``--room-drr``
(default 0 dB: a microphone at the hall's critical distance) under the direct sound, and pink
noise ``--room-snr`` (30 dB) under the music; the renders are dry, as a feed from a mixing
desk is.
``--controller`` sends the moves to another board's emulator: ``asc16`` (the AL5A on the
thesis's board) or ``rcb1`` (the KHR-1's), which take no speed: there each move leaves as a ramp
of frames (as ``play`` sends a move there), and lands when the servo model's joints arrive on its
last frame's positions (:func:`_ramp_landings`); ``maestro`` (the AL5A on a Pololu Maestro at
115200 baud) and ``dynamixel`` (the example four-servo X-series arm, ``examples/robots/dxl_arm.yaml``,
at 57600) take a speed per channel, told only where it changes. The speed-limit timing
(``model="speed"``) is the SSC-32's alone.
``--paced`` also runs ``melomotion listen --input-file`` on the 5-minute render at real-time pace
(5 minutes) and reports the whole command's CPU (user + system, from the kernel) over its wall
time: imports, model load, logging and the driver included.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from pathlib import Path

from _songs import to_midi
from audio_accuracy import pickup

SET = Path(__file__).resolve().parents[2] / "shared" / "reference" / "real_audio"
WARMUP_S = 8.0
PIECES = [  # (name, tempo change factor at half-way, or None)
    ("joplin/maple_leaf_rag", 1.10),
    ("haydn/opus1no1/movement3", 1.10),
    ("schubert/Lindenbaum", 1.10),
    ("ryansMammoth/AcrobatsHornpipe", 1.10),
    ("joplin/maple_leaf_rag", None),
    ("bach/bwv66.6", None),
    ("bundled:beethoven_5.mid", None),
]
HELD_OUT = [
    ("mozart/k80/movement1", 1.10),
    ("beethoven/opus18no1/movement1", 1.10),
    ("bach/bwv57.8", 1.10),
    ("schumann_clara/opus17/movement3", 1.10),
    ("haydn/opus74no1/movement2", 1.10),
    ("verdi/laDonnaEMobile", 1.10),
    ("corelli/opus3no1/1grave", 1.10),
]
FRESH = [  # added after the long notes' accent was chosen (its regular gain has seen them
    # since, with DOTTED: ACCENT_GAIN_REGULAR 20 over 15 on all thirty): the next five
    # hornpipes after the Acrobat's in the corpus's order, three in dotted rhythm, two even,
    # and its first reel (its first jig's repeats do not expand)
    ("ryansMammoth/AdmiralsHornpipe", 1.10),
    ("ryansMammoth/AlbemarleHornpipe", 1.10),
    ("ryansMammoth/AlmacksHornpipe", 1.10),
    ("ryansMammoth/AmateurHornpipe", 1.10),
    ("ryansMammoth/AmazonHornpipe", 1.10),
    ("ryansMammoth/7thRegimentReel", 1.10),
    # and, once these had been looked at, the next four in dotted rhythm (the ones whose ABC
    # has at least 20 broken-rhythm marks, ">"), to check the accent where nothing was tried
    ("ryansMammoth/AspinwallHornpipe", 1.10),
    ("ryansMammoth/AutographHornpipe", 1.10),
    ("ryansMammoth/BeesWingsHornpipe", 1.10),
    ("ryansMammoth/BestShotHornpipe", 1.10),
]
DOTTED = [  # the next fifty-one in dotted rhythm (same rule), added to judge the regular long
    # notes' accent (listen.ACCENT_GAIN_REGULAR): the first ten chose 8 over none, the next
    # ten 20 over 8; all twenty were then run at 15 and 20; the next ten judged the pulse of
    # long notes (module docstring of listen)
    *[
        (f"ryansMammoth/{tune}Hornpipe", 1.10)
        for tune in (
            "Buckleys Carnival Centennial Champion ClearTheTrack Columbia Copenhagen "
            "Cosmopolitan DickSands ElksFestival EveryBodys Fantastic FerryBridge Fijiyama "
            "Flocktons FredWilsons GlobeTrotters GoAsYouPlease GoldenTresses Idyl "
            # and the next ten, unseen when the pulse of long notes was judged
            "JauntingCar JimmyLinns LePetres Lincolns Lockers MadameDelCaros MarshallHills "
            "Mazeppa Mineapolis NationalGuards "
            # and the last twenty-one by the same rule: the first ten chose the gain of a run
            # of regular long notes and the mixing of the two tempo models (80 and 200 alike,
            # the smaller kept), the last eleven, unseen until then, judged them
            "Norfolk NortonsFavorite Nymrod OldTanglefoot OliveBranch Olympic Palmetto "
            "PeachBlossom PoppyLeaf Princess "
            "RedCross Rialto Shunsters SouvenirDeVenice StBotolph StarOfTheEast Velocipede "
            "Vendome Vestris Victoria VillageBells"
        ).split()
    ]
]


def _tunes(names: str) -> list[tuple[str, float]]:
    """Ryan's Mammoth tunes (their corpus names, space-separated), each with its tempo raised
    by 10 % half-way."""
    return [(f"ryansMammoth/{tune}", 1.10) for tune in names.split()]


def _at_tempo(tunes: list[tuple[str, float]], bpm: int = 116) -> list[tuple[str, float]]:
    """``tunes`` with each one's beat at ``bpm`` (a piece name's ``@BPM``: :func:`_piece`)."""
    return [(f"{name}@{bpm}", factor) for name, factor in tunes]


# the first twelve clogs and eight strathspeys of the corpus (in its order) whose ABC has at
# least 20 broken-rhythm marks, ">": none of the tunes above was one; added to judge the short
# note's penalty, the salience of regular long notes and the pulse's tempo (module docstring of
# listen), which had seen only the sets above
DANCES = _tunes(
    "AvalancheLancashireClog BernadosFavoriteLancashireClog BlueStockingClog BlueVelvetClog "
    "BobTaylorsClog BonnieAnnieClog CameronsFavoriteLancashireClog CincinnatiLancashireClog "
    "CityLifeClog DickCarrolsClog DickieRogersPedestalClog EarlyMornLancashireClog "
    "42dHighlandRegimentStrathspey AWillieWeHaveMissdYouStrathspey "
    "AlistairMaclalastairStrathspey BonnieLassieStrathspey DuchessOfAtholsStrathspey "
    "DuncanDavidsonStrathspey ImOerYoungToMarryYetStrathspey JarnovichesStrathspey"
)
# the next eight clogs and four strathspeys by the same rule, added to judge the long note that
# is longer than the one before it (module docstring of listen), which had seen only the above
LATER_DANCES = _tunes(
    "EmpressClog FaganAndFentonsClog FishermansFrolicLancashireClog "
    "FlyByNightLancashireClog GraysOperaHouseClog GreatWesternLancashireClog "
    "JenningsChampionClog JohnieQueensClog LadyBairdsStrathspey LadyLoudensStrathspey "
    "LadyMaryRamsaysStrathspey LassWithTheYellowCoateeStrathspey"
)
# the next twelve clogs and eight strathspeys by the same rule, added to judge the tempo heard
# in the intervals between onsets (module docstring of listen), which had seen only the above
NEXT_DANCES = _tunes(
    "LadyTempletonsClog LarryONielsClog LeesDoubleClog LotusClubLancashireClog "
    "LouisvilleClog MinnieFostersClog MinstrelsFancyClog MonarchClog MoneyInAdvanceClog "
    "MunciesFavoriteLancashireClog NewOrleansLancashireClog NightingaleClog "
    "LordAlexanderGordonsStrathspey LordByronsFavoriteStrathspey MaidOfIslaStrathspey "
    "MarquisOfHuntlysStrathspey MissStuartsStrathspey MoneyMuskStrathspey "
    "MrWorthlandsStrathspey PushAboutTheJorumStrathspey"
)
# the last eight clogs and two strathspeys by the same rule, and the twenty next dances with
# their tempo lowered by 10 %, not raised (every set above is raised): added to judge the beat
# placed where the pairs of onsets fall (module docstring of listen), which had seen the above
LAST_DANCES = _tunes(
    "NoveltyLancashireClog OldIronsidesLancashireClog OnTheRoadClog RememberanceOfDublinClog "
    "SkipRopeClog SouvenirLancashireClog StatueClog TammanyRingClog "
    "SandyBuchanansStrathspey WhatTheDeilAilsYouStrathspey"
)
SLOWER = [(name, 0.90) for name, _factor in NEXT_DANCES]
# the first ten reels and ten jigs of the corpus (in its order) in none of the sets above whose
# repeats music21 can expand (it cannot for the Abitha Muggins' Favorite Reel and the Annie
# Hughes' Jig), added to judge the held note's rule (module docstring of listen) on dance
# families nothing had been chosen on: even eighths, and 6/8 (the metre's long notes, in listen,
# were later built on its ten jigs)
REELS_JIGS = _tunes(
    "AcaciaReel AfterTheHareReel AlhambraReel AllAboardReel AllTheGoReel AllTheRageReel "
    "AllTheWayToGalwayReel AllyCroakersFavoriteReel ArbanaReel ArkansasTravellerReel "
    "BannocksOBarleyMealJig BarneyBrallagansJig BarneysGoatJig BattleTheCashJig "
    "BelleOfTheKitchenJig BillyORourkesJig BillyPattersonsFavoriteJig "
    "BillyTheBarberShavedHisFatherJig BirdOnTheWingJig BlackSheepJig"
)
# the ten jigs above at a dance's tempo, a dotted quarter at 116 beats a minute (music21 writes
# them at a quarter of 120, a dotted quarter of 80, slower than jigs are danced: at that tempo
# their eighths, 0.25 s, lie on the long note's threshold), added with the compound meter's
# rule (module docstring of listen), which was chosen on them: seen
JIGS_AT_DANCE_TEMPO = _at_tempo([tune for tune in REELS_JIGS if "Jig" in tune[0]])
# the next ten jigs of the corpus (music21 cannot expand the Boss Jig's repeats) at the same
# tempo, added to judge that rule on jigs it had not been chosen on: as it was, it met 0 of 10
# (1 without it); its hold was then changed on them (module docstring of listen): seen
NEXT_JIGS = _at_tempo(
    _tunes(
        "BlivensFavoriteJig BloomingMeadowsJig BobChadducksJig BobbingForEelsJig "
        "BostonCaledonianClubsJig BottleOfBrandyJig BoysOfBockhillJig BridalJig "
        "BriskYoungLadsJig BrokenLanternJig"
    )
)
# and the ten after those, run once with the rule as it stood, chosen on nothing (the share of
# its reseed was later chosen on all thirty jigs at 116: seen)
LATER_JIGS = _at_tempo(
    _tunes(
        "BullyForYouJig BundleAndGoJig ButcherBoyJig ButchersMarchJig ButterMilkAndPrateesJig "
        "ButterMilkMarysJig CampMeetingJig CaptainHolmesJig CastleGardenJig CastlesInTheAirJig"
    )
)
# and the ten after those, added to judge a rule for a jig's bars of three two-eighth beats
# that did not land (it changed none of them, and misjudged three-four below); two of their
# traces were read, nothing was chosen on them
NEW_JIGS = _at_tempo(
    _tunes(
        "CatInTheHopperJig CatchClubJig CatholicBillsJig CatholicBoysJig CherishTheLadiesJig "
        "ChorusJig CloseToTheFloorJig CockAndTheHenJig ComeToTheRaffleJig ComeUnderMyDimityJig"
    )
)
# three-four, the check on every compound-meter rule: the first ten tunes of O'Neill's 1850
# (its files in order; a second setting of a tune skipped) in 3/4 with at least half their
# notes eighths and repeats music21 can expand, at a waltz's 150 quarters a minute: running
# eighths with a long note a bar, as in a jig heard at two eighths, but a beat of a quarter
TRIPLE = _at_tempo(
    [
        (f"oneills1850/{tune}", 1.10)
        for tune in (
            "0001-0050#11 0001-0050#30 0001-0050#35 0051-0100#19 0051-0100#24 0101-0200#17 "
            "0101-0200#22 0101-0200#28 0101-0200#37 0101-0200#60"
        ).split()
    ],
    150,
)
# O'Neill's 1850 dance music, in none of the sets above: its first ten reels in 2/2 (its file
# 1276-1375 in order; a second setting of a tune and tunes written in 1/4 or 1/8 skipped) and
# its first ten hornpipes (1625-1700, a second setting skipped), at music21's tempo, added to
# judge the long notes regular four beats apart (module docstring of listen), chosen on the
# sets above: unseen when it was judged
ONEILLS_DANCES = [
    (f"oneills1850/{tune}", 1.10)
    for tune in (
        "1276-1375#0 1276-1375#1 1276-1375#3 1276-1375#4 1276-1375#5 1276-1375#8 1276-1375#9 "
        "1276-1375#10 1276-1375#11 1276-1375#12 1625-1700#0 1625-1700#1 1625-1700#2 "
        "1625-1700#3 1625-1700#4 1625-1700#6 1625-1700#7 1625-1700#8 1625-1700#9 1625-1700#10"
    ).split()
]
SETS = {  # --set's groups, in the benchmark's order; a clip's row names its group but the first
    "tuned": PIECES,
    "held-out": HELD_OUT,
    "fresh": FRESH,
    "dotted": DOTTED,
    "dances": DANCES,
    "later-dances": LATER_DANCES,
    "next-dances": NEXT_DANCES,
    "last-dances": LAST_DANCES,
    "slower": SLOWER,
    "reels-jigs": REELS_JIGS,
    "jigs-at-dance-tempo": JIGS_AT_DANCE_TEMPO,
    "next-jigs": NEXT_JIGS,
    "later-jigs": LATER_JIGS,
    "new-jigs": NEW_JIGS,
    "triple": TRIPLE,
    "oneills-dances": ONEILLS_DANCES,
}
FIVE_MINUTES = "beethoven/opus18no1/movement1"  # rendered, cut to 300 s: the CPU measure
MIN_HIT = 0.8  # a clip meets 30 / 60 ms only with this share of its beats landed on
MAX_S = 200.0  # longer renders are cut here (the tempo change lies before)
# --tempo-given: the beat a listener taps, the score's beat by octaves into this range (bpm), about
# the 2 Hz where tapping a beat is likeliest (van Noorden and Moelants, "Resonance in the perception
# of musical pulse", JNMR 28(1), 1999): a 2/2 hornpipe's quarters, not its half notes
TAPPED_BPM = (80.0, 160.0)
# --tapped: the beats tapped (the second to the fifth) and each tap's error, a normal one of this
# SD: people tapping along with music they know are off by some tens of ms (Repp, "Sensorimotor
# synchronization: a review of the tapping literature", Psychon. Bull. Rev. 12(6), 2005)
TAP_BEATS = slice(1, 5)
TAP_ERROR_S = 0.02
# --counted-in: the operator counts the music in, tapping this many beats in a silence before it
# (a conductor's or a band leader's "one, two, three, four"), the first this long after the clip's
# start
COUNT_IN = 4
COUNT_IN_LEAD_S = 0.5
# --block-ms: the clip is heard in blocks this long (listen_file's; a sound card gives its own)
BLOCK_MS = 10.0
GAIN_DB = 0.0  # --gain-db: every clip's level changed by this much before it is heard
ROOM_S = 0.0  # --room: the clip heard through a hall with this reverberation time (RT60, s) ...
ROOM_DRR_DB = 0.0  # ... its direct sound this much louder than the reverberation ...
ROOM_SNR_DB = 30.0  # ... and the hall's noise (pink) this much under the music's RMS
AUTO_GAIN = False  # --auto-gain: the live path hears every clip at one level (listen --auto-gain)
# --controller: the board the moves are sent to, and the robot it drives: the SSC-32 (the
# default: group moves with a time, T) or, taking no speed, the ASC16 (the thesis's board) and
# the RCB-1, where each move leaves as a ramp of frames (LiveDance._out)
CONTROLLER = "ssc32"
ROBOT_OF = {
    "ssc32": "al5a",
    "asc16": "al5a",
    "rcb1": "khr1",
    "maestro": "al5a",
    "dynamixel": str(Path(__file__).resolve().parents[1] / "examples" / "robots" / "dxl_arm.yaml"),
}
BAUD_OF = {"ssc32": 115200}  # the others at their driver's default
# --tapped-along: the operator keeps time as people tapping with a sequence do, by linear phase
# and period correction (Mates, "A model of synchronization of motor acts to a stimulus sequence",
# Biol. Cybern. 70, 1994; Repp and Keller, "Adaptation to tempo changes in sensorimotor
# synchronization", QJEP 57A(3), 2004, who measured phase correction near 0.5 and a period
# correction that follows a tempo change in a few taps): each tap comes the operator's own period
# after the last, less ALONG_PHASE of the last tap's asynchrony, and the period itself moves by
# ALONG_PERIOD of it; the taps' noise is set so that at a steady tempo their asynchrony's SD is
# TAP_ERROR_S. After a tempo change the operator's taps lag for some beats, as a person's do.
ALONG_PHASE = 0.5
ALONG_PERIOD = 0.2


def with_tempo_change(mid: Path, factor: float, out: Path) -> tuple[Path, float]:
    """``mid`` with every tempo from half-way on multiplied by ``factor``; (file, change s)."""
    import mido

    f = mido.MidiFile(str(mid))
    total = max(sum(m.time for m in t) for t in f.tracks)
    half = total // 2
    tempo = 500000
    for t in f.tracks:
        tick = 0
        for m in t:
            tick += m.time
            if m.type == "set_tempo" and tick <= half:
                tempo = m.tempo
    for t in f.tracks:
        tick, events = 0, []
        for m in t:
            tick += m.time
            events.append((tick, m))
        fixed = [
            (k, m.copy(tempo=int(m.tempo / factor)) if m.type == "set_tempo" and k > half else m)
            for k, m in events
        ]
        if t is f.tracks[0]:
            fixed.append((half, mido.MetaMessage("set_tempo", tempo=int(tempo / factor))))
            fixed.sort(key=lambda e: (e[0], e[1].type != "set_tempo"))
            # the end of the track stays last (a conductor track may end before half-way)
            fixed = [e for e in fixed if e[1].type != "end_of_track"]
            fixed.append((max(k for k, _m in fixed), mido.MetaMessage("end_of_track")))
        t.clear()
        last = 0
        for k, m in fixed:
            t.append(m.copy(time=k - last))
            last = k
    path = out / f"{mid.stem}_tempo{factor:g}.mid"
    f.save(str(path))
    from melomotion.music import read_song

    s = read_song(path)
    return path, s.tempo_map.tick_to_seconds(half)


def at_beat_tempo(mid: Path, bpm: float, out: Path) -> Path:
    """``mid`` with every tempo scaled so that its first one puts the metrical beat of its first
    time signature (a dotted quarter in 6/8, 9/8 and 12/8, else the denominator's note) at
    ``bpm``."""
    import mido
    from audio_accuracy import _beat_unit

    f = mido.MidiFile(str(mid))
    msgs = [m for t in f.tracks for m in t]
    tempo = next((m.tempo for m in msgs if m.type == "set_tempo"), 500000)
    sig = next((m for m in msgs if m.type == "time_signature"), None)
    quarters = _beat_unit(sig) if sig else 1.0  # the beat, in quarter notes
    scale = bpm / (60e6 / tempo / quarters)
    for t in f.tracks:
        for m in t:
            if m.type == "set_tempo":
                m.tempo = int(round(m.tempo / scale))
    path = out / f"{mid.stem}_at{bpm:g}.mid"
    f.save(str(path))
    return path


def render(mid: Path, out: Path) -> Path:
    """The MIDI file as the show would play it (FluidSynth through melomotion's renderer, which
    stops at the song's end: a note left sounding does not render for ever)."""
    import soundfile as sf

    from melomotion.music.synth import song_audio

    data, sr, _how = song_audio(mid)
    wav = out / (mid.stem + ".wav")
    sf.write(str(wav), data, sr)
    return wav


def ref_beats(mid: Path, name: str, per: int = 1) -> tuple[list[float] | None, float]:
    """The beats the score's bars name (module docstring), and the last note's onset: the
    scored span ends there (a final held chord has beats in the score, none to hear); a beat
    after it where it falls between two. ``per``: that many to each beat, its halves or thirds
    counted in each bar (``None`` for the bundled song, which has no bars: :func:`at_level`
    splits the gaps between its beats)."""
    from audio_accuracy import at_quarters, bar_beats, meter_beats

    from melomotion.music import read_song

    song = read_song(mid)
    last = max(n.start_s for t in song.tracks for n in t.notes)
    bars = bar_beats(name, per=per)
    if bars is None:  # a bundled song: no score, its MIDI file's time signatures
        return (meter_beats(song, pickup(name)) if per == 1 else None), last
    beats = at_quarters(song, bars)
    while len(beats) >= 2 and beats[-1] < last:  # a last note between the beats: the next one
        beats.append(2 * beats[-1] - beats[-2])
    return beats, last


def at_level(ref, times, finer=None):
    """``(grid, k)``: the reference at the metrical level the ``times`` keep, ``k`` reference
    beats a grid beat (1/3, 1/2: subdivisions; 2, 3: every second or third beat, in the phase
    the times sit nearest) (module docstring). ``finer``: the subdivisions counted in the
    score's bars, ``{2: halves, 3: thirds}``; without them the gaps between beats are split
    evenly (across a bar that does not add up, a half falls between two notes)."""
    import numpy as np

    r = np.asarray(ref, float)
    t = np.asarray(times, float)
    if len(t) < 3 or len(r) < 4:
        return r, 1
    ratio = float(np.median(np.diff(t)) / np.median(np.diff(r)))
    k = min((1 / 3, 1 / 2, 1, 2, 3), key=lambda c: abs(math.log(ratio / c)))
    if k < 1:
        n = round(1 / k)
        if finer and finer.get(n) is not None:
            return np.asarray(finer[n], float), k
        parts = [r[:-1] + (r[1:] - r[:-1]) * j / n for j in range(n)]
        return np.sort(np.concatenate([*parts, r[-1:]])), k
    if k > 1:
        best = None
        for phase in range(int(k)):
            g = r[phase :: int(k)]
            err = float(np.median([np.min(np.abs(g - x)) for x in t]))
            if best is None or err < best[0]:
                best = (err, g)
        return best[1], k
    return r, 1


def _wire(emu):
    """The emulator's in-memory port, keeping what each write decoded to."""
    from melomotion.drivers.emulators import EmulatorPort

    class Wire(EmulatorPort):
        def __init__(self, emu):
            super().__init__(emu)
            self.writes: list[tuple[bytes, list]] = []

        def written(self, data, received, settings):
            self.writes.append((data, received, settings))

    return Wire(emu)


def emulated(robot, baud: int | None = None, ctrl: str = "ssc32"):
    """An open driver for controller ``ctrl`` (the SSC-32 by default) whose wire is that
    controller's emulator: ``(emulator, wire, driver)``. The wire keeps what each write decoded
    to and, from the driver, the input clock's time each was sent at (what :func:`landings`
    times the moves by)."""
    from melomotion.drivers import get_driver
    from melomotion.drivers.emulators import EMULATORS

    emu = EMULATORS[ctrl](robot)
    wire = _wire(emu)
    opts = {"baud": baud} if baud else {}
    drv = get_driver(ctrl)(robot, "/dev/emulated", serial=wire, **opts)
    drv.open()
    wire.writes.clear()
    wire.times = []
    write = drv.write

    def timed(data, at=None):
        if data:
            wire.times.append(at)
        return write(data, at)

    drv.write = timed
    return emu, wire, drv


def landings(dance, robot, wire, drv, model: str = "servo") -> list[float]:
    """Each move's landing: the emulator's decoded targets, each group move at its distance
    over its time (``T``), taking effect the bytes' transmit time and the robot's latency after
    they were sent, through the servo model (:func:`melomotion.motion.follow`: each joint's
    speed and acceleration limits, as ``simulate`` and ``tests/test_plan_to_wire.py`` run it);
    a move lands when its joints arrive on its targets. A move is paired with the write of its
    own bytes: the writes between (set-up, the slow way home in a silence) move the servos too
    and are followed, but land nothing.

    On a Maestro or a Dynamixel bus a move's speeds are what each channel was told last (the encoder tells a
    speed only where it changes).

    ``model="speed"``: each joint at its speed limit from the moment its bytes take effect,
    with no acceleration (the benchmark's only model until December 2026, and how the listener
    timed its moves then; by the servo model those moves landed some 125 ms after that; the
    listener now leads by the trapezoid, so by this model its moves land that much early)."""
    if model == "speed":
        return _at_speed(dance, robot, wire, drv)
    if not drv.capabilities().speed:
        return _ramp_landings(dance, robot, wire, drv)
    from melomotion.drivers.emulators.protocols import (
        DynamixelEmulator,
        MaestroEmulator,
        SSC32Emulator,
    )
    from melomotion.motion.commanded import SetPoint
    from melomotion.performance import Cue

    if drv.name in ("maestro", "dynamixel"):
        told: dict = {}  # a channel keeps the speed it was told last
        emulator = MaestroEmulator if drv.name == "maestro" else DynamixelEmulator

        def move(decoded, settings):
            return emulator.move(robot, decoded, settings, told)
    else:
        by_ch = {
            j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers
        }
        units = {ch: j.controllers["ssc32"].to_units(j.home) for ch, j in by_ch.items()}

        def move(decoded, settings):
            return SSC32Emulator.move(robot, decoded, settings, units)

    lat = robot.show.latency_ms / 1000
    if getattr(dance.sent, "start", 0):  # a clip longer than the moves a listener keeps
        raise SystemExit(
            f"live_timing: the listener kept only its last {len(dance.sent.items)} moves"
        )
    moves = iter(dance.sent)
    c = next(moves, None)
    sps, cues = [], []
    for at, (data, decoded, settings) in zip(wire.times, wire.writes, strict=True):
        targets, speeds = move(decoded, settings)
        if not targets:
            continue
        t = at + drv.transmit_time(len(data)) + lat
        mine = c is not None and data == c.data and abs(at - c.send) < 1e-9
        sps.append(SetPoint(t, targets, speeds or None, None, len(cues) if mine else -1, mine, t))
        if mine:
            cues.append(Cue(max(c.beat, 0.0), dict(targets)))
            c = next(moves, None)
    return _followed(robot, sps, cues)


def _ramp_landings(dance, robot, wire, drv) -> list[float]:
    """:func:`landings` on a controller that takes no speed (the ASC16, the RCB-1): each move
    left as a ramp of frames, each frame a write of its own at its own time, the move's bytes
    (``dance.sent``'s ``data``) those frames' bytes in a row; each frame's decoded positions (an
    RCB-1 frame names every channel: those a frame does not change are left out) take effect its
    transmit time and the robot's latency after it was sent, and the move lands when the servo
    model's joints arrive on its last frame's."""
    from melomotion.drivers.emulators import EMULATORS
    from melomotion.motion.commanded import SetPoint
    from melomotion.performance import Cue

    ctrl = drv.name
    key_of = EMULATORS[ctrl].key_of
    by_key = {key_of(j.controllers[ctrl]): j for j in robot.joints if ctrl in j.controllers}
    lat = robot.show.latency_ms / 1000
    if getattr(dance.sent, "start", 0):
        raise SystemExit(
            f"live_timing: the listener kept only its last {len(dance.sent.items)} moves"
        )
    last = dict(robot.home)
    sps, cues = [], []
    writes = list(zip(wire.times, wire.writes, strict=True))

    def frame(i: int) -> SetPoint:
        at, (data, decoded, _settings) = writes[i]
        got = {}
        for key, units in decoded:
            j = by_key.get(key)
            if j is not None:
                deg = j.controllers[ctrl].to_degrees(units)
                if deg != last[j.name]:
                    got[j.name] = deg
                last[j.name] = deg
        t = at + drv.transmit_time(len(data)) + lat
        return SetPoint(t, got, None, None, -1, False, t)

    moves = iter(dance.sent)
    c = next(moves, None)
    i = 0
    while i < len(writes):
        at, (data, _decoded, _settings) = writes[i]
        if c is None or abs(at - c.send) > 1e-9 or not c.data.startswith(data):
            sps.append(frame(i))  # a write of its own: the set-up, a sway, the way home
            i += 1
            continue
        got = b""
        while got != c.data and i < len(writes):
            got += writes[i][1][0]
            sps.append(frame(i))
            i += 1
        if got != c.data:
            raise SystemExit("live_timing: a move's frames are not its bytes")
        sp = sps[-1]
        targets = {n: last[n] for n in c.targets}  # as the controller took them (its rounding)
        sps[-1] = SetPoint(sp.t, {**sp.targets, **targets}, None, None, len(cues), True, sp.t)
        cues.append(Cue(max(c.beat, 0.0), targets))
        c = next(moves, None)
    return _followed(robot, sps, cues)


def _followed(robot, sps, cues) -> list[float]:
    """The landings of ``cues`` (the set-points ``sps`` marked with their index, on the
    controller's own values), through the servo model (:func:`melomotion.motion.follow`)."""
    from melomotion.motion import follow
    from melomotion.performance import Performance

    if not cues:
        return []
    end = max(c.t for c in cues) + 2.0
    perf = Performance(robot, "dance", "expressive", tuple(cues), {"duration_s": end})
    arrivals: dict[int, list] = {}
    for r in follow(perf, sps, rate=1000.0).report.reaches:
        arrivals.setdefault(r.cue, []).append(r.arrival)
    return [cues[k].t + max(a) for k, a in sorted(arrivals.items()) if k >= 0 and None not in a]


def _at_speed(dance, robot, wire, drv) -> list[float]:
    """:func:`landings` with each joint at its speed limit, no acceleration."""
    by_ch = {j.controllers["ssc32"].channel: j for j in robot.joints if "ssc32" in j.controllers}
    pose = dict(robot.home)
    lat = robot.show.latency_ms / 1000
    out = []
    writes = iter(wire.writes)
    for c in dance.sent:
        for data, decoded, _settings in writes:
            travel = 0.0
            for ch, units in decoded:
                j = by_ch[ch]
                deg = j.controllers["ssc32"].to_degrees(units)
                travel = max(travel, abs(deg - pose[j.name]) / j.max_speed_dps)
                pose[j.name] = deg
            if data == c.data:
                out.append(c.send + drv.transmit_time(len(c.data)) + lat + travel)
                break
    return out


def asynchrony(times, ref, start, end):
    import numpy as np

    r = np.asarray(ref)
    e = [float(t - r[np.argmin(np.abs(r - t))]) for t in times if start <= t <= end]
    return e


def score(times, ref, start, change=None, end=None):
    """Asynchrony, beats hit and beats to follow a tempo change, from ``start`` to ``end``
    (default: the last reference beat)."""
    import numpy as np

    end = (ref[-1] if end is None else end) + 0.1
    signed = np.asarray(asynchrony(times, ref, start, end))
    e = np.abs(signed)
    near = signed[e <= 0.07]  # the landings on a beat: how late (+) or early (-) they are
    r = np.asarray([b for b in ref if start <= b <= end])
    tt = np.asarray(times)
    hit = sum(1 for b in r if len(tt) and np.min(np.abs(tt - b)) <= 0.07) / max(1, len(r))
    follow = None
    if change is not None:
        after = [b for b in ref if b >= change]
        follow = len(after)
        for k in range(len(after)):
            ok = all(len(tt) and np.min(np.abs(tt - b)) <= 0.06 for b in after[k : k + 8])
            if ok:
                follow = k
                break
    return {
        "mean_ms": float(np.mean(e) * 1e3) if len(e) else float("nan"),
        "p95_ms": float(np.percentile(e, 95) * 1e3) if len(e) else float("nan"),
        "hit": hit,
        "follow": follow,
        "late_ms": float(np.median(near) * 1e3) if len(near) else float("nan"),
    }


def through_room(y, sr: int, rt60: float, drr_db: float, snr_db: float, seed: int = 0):
    """``y`` as a microphone in a hall hears it: convolved with a synthetic impulse response,
    the direct sound then, from 5 ms, Gaussian noise under an exponential decay that falls by
    60 dB in ``rt60`` s (Schroeder's statistical model of late reverberation; the usual
    stand-in for a measured room, e.g. Lehmann and Johansson, JASA 124(1), 2008), its energy
    ``drr_db`` under the direct sound's; then pink noise (a hall's air handling, an audience)
    ``snr_db`` under the music's RMS. Scaled back to the clip's own RMS, so that the level is
    not what changes."""
    import numpy as np
    from scipy.signal import fftconvolve

    rng = np.random.default_rng(seed)
    n = int(rt60 * sr)
    t = np.arange(n) / sr
    tail = rng.standard_normal(n) * np.exp(-6.9078 * t / rt60)
    tail[: int(0.005 * sr)] = 0.0
    h = tail * 10 ** (-drr_db / 20) / np.sqrt(np.sum(tail**2))
    h[0] = 1.0  # the direct sound
    x = np.asarray(y, np.float64)
    rms = float(np.sqrt(np.mean(x**2)))
    wet = fftconvolve(x, h)[: len(x)]
    wet *= rms / float(np.sqrt(np.mean(wet**2)))
    spec = np.fft.rfft(rng.standard_normal(len(x)))
    f = np.fft.rfftfreq(len(x), 1.0 / sr)
    spec[1:] /= np.sqrt(f[1:])  # 1/f power: pink
    spec[0] = 0.0
    noise = np.fft.irfft(spec, len(x))
    noise *= rms * 10 ** (-snr_db / 20) / float(np.sqrt(np.mean(noise**2)))
    out = wet + noise
    return (out * min(1.0, 0.99 / float(np.max(np.abs(out))))).astype(np.float32)


def run_clip(
    path: Path,
    ref,
    change=None,
    max_s: float | None = MAX_S,
    end=None,
    onsets: bool = False,
    finer=None,
    tempo: float | None = None,
    taps=None,
    start: float | None = None,
    count_in: int = 0,
):
    """One clip through the live path and the offline tracker (``tempo``: given to the live path,
    as ``melomotion listen --tempo`` gives it; ``taps``: tapped, s, as ``listen --tap``;
    ``start``: scored from here, no warm-up, where the clip is counted in; ``count_in``: the
    beats tapped in its silence, as ``listen --count-in``).
    ``onsets``: ``ref`` is a clip's annotated note onsets, not a beat grid: each landing is scored against its nearest onset,
    with no metrical level (onsets are not a regular grid), and the chance figure (landings at
    random times) is reported next to it. ``finer``: the reference's subdivisions
    (:func:`at_level`)."""
    import resource

    import numpy as np
    import soundfile as sf

    from melomotion.live.listen import listen_file, read_clip
    from melomotion.music import beat_model
    from melomotion.robots import load_robot

    # a clip cut, or heard at another level or in a hall, is written to a scratch folder:
    # never next to the clip (the real clips' folder is a read-only reference)
    with tempfile.TemporaryDirectory(prefix="live_timing_") as tmp:
        scratch = Path(tmp)
        y, sr = read_clip(path)
        if max_s and len(y) > max_s * sr:
            y = y[: int(max_s * sr)]
            path = scratch / (path.stem + "_cut.wav")
            sf.write(str(path), y, sr)
        if GAIN_DB:  # the input's level, as a sound card's gain sets it (both paths hear it)
            y = y * 10 ** (GAIN_DB / 20)
            if float(np.max(np.abs(y))) >= 1.0:
                raise SystemExit(f"live_timing: {path.name} clips at --gain-db {GAIN_DB:g}")
            path = scratch / (path.stem + f"_gain{GAIN_DB:+g}.wav")
            sf.write(str(path), y, sr, subtype="FLOAT")
        if ROOM_S:  # a microphone in a hall: both paths hear it
            y = through_room(y, sr, ROOM_S, ROOM_DRR_DB, ROOM_SNR_DB)
            path = scratch / (path.stem + f"_room{ROOM_S:g}_{ROOM_DRR_DB:g}_{ROOM_SNR_DB:g}.wav")
            sf.write(str(path), y, sr, subtype="FLOAT")
        dur = len(y) / sr
        ref = [b for b in ref if b <= dur]
        end = min(end if end is not None else ref[-1], dur)
        if change is not None and change > end - 8:  # the change was cut off with the clip's end
            change = None
        robot = load_robot(ROBOT_OF[CONTROLLER])
        emu, wire, drv = emulated(robot, BAUD_OF.get(CONTROLLER), CONTROLLER)
        c0 = resource.getrusage(resource.RUSAGE_SELF)
        t0 = time.perf_counter()
        block = round(BLOCK_MS / 1000 * sr)  # samples a block, as a sound card gives them
        dance = listen_file(
            path,
            drv,
            pace=0,
            tempo=tempo,
            taps=taps,
            count_in=count_in,
            block=block,
            auto_gain=AUTO_GAIN,
        )
        wall = time.perf_counter() - t0
        c1 = resource.getrusage(resource.RUSAGE_SELF)
    cpu = (c1.ru_utime - c0.ru_utime) + (c1.ru_stime - c0.ru_stime)
    land = landings(dance, robot, wire, drv)
    if start is None:
        start = WARMUP_S if dur > WARMUP_S + 4 else 0.0
    heard = [t for t in land if t >= start]
    if finer:
        finer = {n: [b for b in g if b <= dur] for n, g in finer.items() if g is not None}
    grid, k = (ref, 1) if onsets else at_level(ref, heard, finer)
    off = list(beat_model.track_beats(y, sr).beats)
    ogrid, ok = (ref, 1) if onsets else at_level(ref, [t for t in off if t >= start], finer)
    return {
        "duration_s": dur,
        "warmup": start,
        "change": change,
        "live_annotated": score(land, ref, start, change, end),
        "live": score(land, list(grid), start, change, end),
        # the same moves timed at the speed limit alone (as the listener did until December
        # 2026), for scale: SSC-32 group moves only
        "live_speed": score(
            landings(dance, robot, wire, drv, model="speed"), list(grid), start, change, end
        )
        if CONTROLLER == "ssc32"
        else None,
        "level": k,
        "offline": score(off, list(ogrid), start, change, end),
        "offline_level": ok,
        "moves": len(land),
        "cpu_per_s": cpu / dur,
        "x_real_time": dur / wall,
        "malformed": len(emu.malformed),
        "landing_ibi_s": float(np.median(np.diff(heard))) if len(heard) > 1 else float("nan"),
        "contrast": beat_contrast(y, sr, ref, start, end),
        "chance": chance(ref, start, end) if onsets else None,
        "sways": dance.sways,
        "lost_share": lost_share(dance, start, end),
        "first_beat": first_beat(land, grid, start) if count_in or taps else None,
    }


def first_beat(times, grid, start) -> float | None:
    """The landing on the first reference beat from ``start`` (at the level kept), in s from it:
    the landing nearest it, if within a quarter of the interval to the next (``None``: none,
    the beat was not danced on). A count-in's music comes in on that beat."""
    import numpy as np

    g = [b for b in grid if b >= start]
    if len(g) < 2 or not len(times):
        return None
    t = np.asarray(times, float)
    e = float(t[np.argmin(np.abs(t - g[0]))] - g[0])
    return e if abs(e) <= 0.25 * (g[1] - g[0]) else None


def chance(ref, start, end, n: int = 20000) -> dict:
    """Mean and p95 absolute asynchrony (ms) of landings at uniformly random times in
    ``start..end`` to the nearest of ``ref``: what a robot deaf to the music would score."""
    import numpy as np

    t = np.random.default_rng(0).uniform(start, end, n)
    r = np.asarray(ref, float)
    e = np.abs(t[:, None] - r[None, :]).min(1)
    return {"mean_ms": float(e.mean() * 1e3), "p95_ms": float(np.percentile(e, 95) * 1e3)}


def ceilings(ref, other, start, end) -> dict:
    """What landing on ``ref`` (one annotator's onsets) could score at best, on the same span
    and terms as the robot: ``other``, the second annotator's onsets, scored as landings (a
    trained listener's own agreement), and the best constant beat grid chosen in hindsight
    (every period 0.2-1.2 s in 2 ms steps, every phase in 5 ms steps; the lowest mean): a
    robot that danced any steady beat, knowing the whole clip in advance."""
    import numpy as np

    r = np.asarray([t for t in ref if start <= t <= end + 0.1], float)
    human = score(list(other), list(ref), start, end=end)
    best = None
    for period in np.arange(0.2, 1.2, 0.002):
        for phase in np.arange(0.0, period, 0.005):
            g = np.arange(start + phase, end + 0.1, period)
            e = np.abs(g[:, None] - r[None, :]).min(1)
            if best is None or e.mean() < best[0]:
                best = (float(e.mean()), g)
    grid = score(list(best[1]), list(ref), start, end=end)
    return {"other annotator": human, "best steady grid in hindsight": grid}


def lost_share(dance, start, end) -> float:
    """The share of ``start..end`` the robot spent with the beat lost (from its log's
    ``beat_lost`` / ``beat_found`` events, kept on the dance; a ``rest``, a silence, ends a
    loss too: the robot rests and the next song is heard afresh)."""
    span, lost, since = max(1e-9, end - start), 0.0, None
    for t, kind in dance.lost_events:
        if kind == "beat_lost" and since is None:
            since = t
        elif kind in ("beat_found", "rest") and since is not None:
            lost += max(0.0, min(t, end) - max(since, start))
            since = None
    if since is not None:
        lost += max(0.0, end - max(since, start))
    return lost / span


def beat_contrast(y, sr, ref, start, end) -> float:
    """How much the audio says where the reference beats are, with nothing of melomotion's in
    it: librosa's SuperFlux onset strength (``lag=1, max_size=3``: Boeck and Widmer 2013) at
    the beats (its largest within a frame of each), over its mean, from ``start`` to ``end``
    (1.0: no more at the beats than anywhere), at the best constant offset within 60 ms
    (librosa's centred 2,048-sample frames put an attack's flux about 40 ms late)."""
    import librosa
    import numpy as np

    hop = 441
    env = librosa.onset.onset_strength(y=y, sr=sr, hop_length=hop, lag=1, max_size=3)
    fps = sr / hop
    a, b = int(start * fps), min(len(env), int(end * fps) + 1)
    frames = np.asarray([int(round(t * fps)) for t in ref if start <= t <= end])
    if not len(frames) or b <= a:
        return float("nan")
    best = 0.0
    for shift in range(-3, 4):
        k = frames + shift
        k = k[(k >= 1) & (k < len(env) - 1)]
        peaks = np.maximum(np.maximum(env[k - 1], env[k]), env[k + 1])
        best = max(best, float(peaks.mean() / max(1e-9, env[a:b].mean())))
    return best


def run_paced(wav: Path, log: Path) -> tuple[float, float]:
    """``melomotion listen --input-file wav`` at real-time pace on the sim driver, as a fresh
    process: (CPU seconds, wall seconds)."""
    import os
    import subprocess

    cmd = [sys.executable, "-m", "melomotion", "listen", "--robot", "al5a"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(
        cmd + ["--input-file", str(wav), "--pace", "1", "--log", str(log)],
        stderr=subprocess.DEVNULL,
    )
    _pid, status, usage = os.wait4(proc.pid, 0)
    if status != 0:
        raise SystemExit("melomotion listen failed on the 5-minute render")
    return usage.ru_utime + usage.ru_stime, time.perf_counter() - t0


def _level(k) -> str:
    """The robot's beats per annotated beat: x2 dances the eighths of a quarter beat."""
    return {1 / 3: "x3", 1 / 2: "x2", 1: "x1", 2: "x1/2", 3: "x1/3"}.get(k, f"x{1 / k:g}")


def _one_thread() -> None:
    """A worker process's numerical libraries on one thread each (``--jobs``)."""
    try:
        from threadpoolctl import threadpool_limits  # scikit-learn's, which librosa brings
    except ImportError:
        return
    threadpool_limits(1)


def tapped(name: str, beats, finer, along: bool = False) -> list[float]:
    """The taps of an operator tapping along with a render (``--tapped``): its beats
    ``TAP_BEATS`` (``along``: every beat from the second, ``--tapped-along``) at the level a
    listener taps (the score's beat, its halves where that is slower than ``TAPPED_BPM``, every
    second where faster), each off by a normal error of ``TAP_ERROR_S``, seeded by the clip's
    ``name``."""
    import numpy as np

    beats = tap_level(beats, finer, beat_division(name.partition("@")[0]))
    rng = np.random.default_rng(sum(map(ord, name)))
    if not along:
        return [float(b + rng.normal(0.0, TAP_ERROR_S)) for b in beats[TAP_BEATS]]
    return keeping_time(beats[1:], rng)


def beat_division(piece: str) -> int:
    """How many parts the beat of a corpus piece's first time signature divides into: 3 in a
    compound meter (6/8: three eighths a dotted quarter), 2 in a simple one and for a bundled
    song."""
    if piece.startswith("bundled:"):
        return 2
    from _songs import corpus_score

    ts = corpus_score(piece).recurse().getElementsByClass("TimeSignature")
    return int(ts[0].beatDivisionCount) if len(ts) else 2


def median_bpm(times) -> float:
    """The tempo (bpm) of the median interval between ``times`` (s)."""
    return 60.0 / statistics.median(b - a for a, b in zip(times, times[1:], strict=False))


def tap_level(beats, finer, division: int = 2) -> list[float]:
    """The beats at the level a listener taps: the score's beat, its ``division`` where that is
    slower than ``TAPPED_BPM`` (a slow 6/8's eighths, not half a dotted quarter, which no note
    marks), every second where faster."""
    bpm = median_bpm(beats[:9])
    if bpm < TAPPED_BPM[0] and finer.get(division) is not None:
        return list(finer[division])
    if bpm >= TAPPED_BPM[1]:
        return list(beats[::2])
    return list(beats)


def counted_in(name: str, beats, finer) -> tuple[float, list[float]]:
    """A count-in (``--counted-in``): the operator taps ``COUNT_IN`` beats in a silence before
    the music, at its first tempo and on its grid, each off by ``TAP_ERROR_S``; the silence is
    as long as the count-in (and ``COUNT_IN_LEAD_S`` before its first tap). (silence s, taps s
    on the padded clip's clock)."""
    import numpy as np

    level = tap_level(beats, finer, beat_division(name.partition("@")[0]))
    ivl = level[1] - level[0]
    pad = max(0.0, COUNT_IN * ivl + COUNT_IN_LEAD_S - level[0])
    rng = np.random.default_rng(sum(map(ord, name)))
    taps = [pad + level[0] - k * ivl + rng.normal(0.0, TAP_ERROR_S) for k in range(COUNT_IN, 0, -1)]
    return pad, [float(t) for t in taps]


def counted_clip(name: str, wav: Path, beats, finer):
    """A render counted in (:func:`counted_in`): ``(silence s, taps, the clip with the silence
    before it, its beats and their subdivisions on the clip's clock)``."""
    pad, taps = counted_in(name, beats, finer)
    shifted = {n: g and [b + pad for b in g] for n, g in finer.items()}
    return pad, taps, padded(wav, pad), [b + pad for b in beats], shifted


def padded(wav: Path, pad: float) -> Path:
    """``wav`` after ``pad`` s of silence."""
    import numpy as np
    import soundfile as sf

    y, sr = sf.read(str(wav), dtype="float32", always_2d=True)
    out = wav.with_name(wav.stem + "_counted.wav")
    sf.write(str(out), np.concatenate([np.zeros((round(pad * sr), y.shape[1]), y.dtype), y]), sr)
    return out


def keeping_time(beats, rng) -> list[float]:
    """An operator's taps along ``beats`` (``--tapped-along``): the first on the first beat,
    each next one the operator's period after the last, corrected by the last asynchrony in phase
    (``ALONG_PHASE``) and period (``ALONG_PERIOD``), the period first the beats' own first
    interval (the operator has heard the tune's beginning), each tap off by a normal noise whose
    SD makes the asynchrony's, at a steady tempo, ``TAP_ERROR_S``. The operator taps once for
    each beat."""
    import numpy as np

    # (asynchrony, period error) evolve by f, the noise entering the asynchrony; its stationary
    # covariance solves the discrete Lyapunov equation v = f v f' + q, here by vectorising
    f = np.array([[1.0 - ALONG_PHASE, 1.0], [-ALONG_PERIOD, 1.0]])
    v = np.linalg.solve(np.eye(4) - np.kron(f, f), np.array([1.0, 0.0, 0.0, 0.0]))
    noise = TAP_ERROR_S / math.sqrt(v[0])
    period = beats[1] - beats[0]
    tap = beats[0] + rng.normal(0.0, TAP_ERROR_S)
    taps = [float(tap)]
    for beat in beats[:-1]:
        asynchrony = tap - beat
        tap = tap + period - ALONG_PHASE * asynchrony + rng.normal(0.0, noise)
        period -= ALONG_PERIOD * asynchrony
        taps.append(float(tap))
    return taps


def _piece(job) -> tuple[str, dict]:
    """One render with its tempo change through :func:`run_clip`: (its row's label, figures).
    ``given``: the live path is given the tempo of the score's first beats (``"tempo"``), or
    has them tapped (``"taps"``), at the level a listener taps (``TAPPED_BPM``); ``warm``:
    scored after the warm-up (``False``: from the start, as a count-in's clip is)."""
    name, factor, out, given, warm = job
    out.mkdir(parents=True, exist_ok=True)
    piece, _, bpm = name.partition("@")  # "@116": its beat at 116 a minute
    mid = to_midi(piece, out)
    if bpm:
        mid = at_beat_tempo(mid, float(bpm), out)
    change = None
    if factor:
        mid, change = with_tempo_change(mid, factor, out)
    wav = render(mid, out)
    label = piece.split(":")[-1] + (f" at {bpm} bpm" if bpm else "")
    label += f" (tempo x{factor:g} at {change:.0f} s)" if factor else ""
    group = next(g for g, members in SETS.items() if (name, factor) in members)
    if group != "tuned":
        label += f" [{group.replace('-', ' ')}]"
    beats, last = ref_beats(mid, piece)
    finer = {n: ref_beats(mid, piece, per=n)[0] for n in (2, 3)}
    tempo = taps = start = None
    count_in = 0
    shift = 0.0  # the music's start on the clip's clock (after a silence, or a count-in)
    if given == "tempo":  # the score's first tempo, by octaves into TAPPED_BPM
        tempo = median_bpm(beats[:9])
        while tempo >= TAPPED_BPM[1]:
            tempo /= 2
        while tempo < TAPPED_BPM[0]:
            tempo *= 2
        label += f" [tempo given: {tempo:.0f}]"
    elif given in ("taps", "along"):
        taps = tapped(name, beats, finer, along=given == "along")
        rate = median_bpm(taps)
        label += f" [tapped{' along' if given == 'along' else ''}: {rate:.0f}]"
    elif given and given.startswith("after:"):  # a show's song: the music after a silence
        pad = float(given.partition(":")[2])
        wav = padded(wav, pad)
        beats = [b + pad for b in beats]
        finer = {n: g and [b + pad for b in g] for n, g in finer.items()}
        last += pad
        shift = pad
        # scored from the warm-up after the music's start (--no-warm-up: from its start, the
        # first seconds after a silence)
        start = pad + (WARMUP_S if warm else 0.0)
        label += f" [after {pad:g} s of silence]"
    elif given in ("count", "count-taps"):  # counted in, in a silence before the music; scored
        # from its start; the count-in said to the listener (listen --count-in), or only tapped
        start, taps, wav, beats, finer = counted_clip(name, wav, beats, finer)
        last += start
        rate = median_bpm(taps)
        count_in = COUNT_IN if given == "count" else 0
        shift = start
        label += f" [counted in: {rate:.0f}{'' if count_in else ', taps only'}]"
    at = change + shift if change is not None else None
    if start is None and not warm:
        start = 0.0
    r = run_clip(
        wav,
        beats,
        at,
        end=last,
        finer=finer,
        tempo=tempo,
        taps=taps,
        start=start,
        count_in=count_in,
    )
    if factor and r["change"] is None:
        label = label.replace(f"tempo x{factor:g} at {change:.0f} s", "steady: cut")
    print(f"  {label}: done", file=sys.stderr, flush=True)
    return label, r


def main(argv=None) -> int:
    global BLOCK_MS, GAIN_DB, AUTO_GAIN, ROOM_S, ROOM_DRR_DB, ROOM_SNR_DB, CONTROLLER
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument(
        "--set",
        choices=("all", *SETS),
        default="all",
    )
    ap.add_argument("--no-five-minutes", action="store_true", help="leave out the CPU clip")
    ap.add_argument(
        "--controller",
        choices=tuple(ROBOT_OF),
        default=CONTROLLER,
        help="the board the moves go to (its emulator): ssc32 (the AL5A's, default), asc16 "
        "(the AL5A on the thesis's board), rcb1 (the KHR-1's; these two take no speed: each "
        "move is a ramp of frames), maestro (the AL5A on a Pololu Maestro) or dynamixel (the "
        "example X-series arm)",
    )
    ap.add_argument(
        "--no-warm-up",
        action="store_true",
        help="score the renders from their start (the baseline for --counted-in)",
    )
    ap.add_argument("--paced", action="store_true", help="the CPU clip at real-time pace too")
    ap.add_argument(
        "--jobs",
        type=int,
        default=1,
        help="renders run side by side in this many processes (the CPU clip runs alone after)",
    )
    ap.add_argument(
        "--clip", help="only the renders whose corpus name contains this (no real clips)"
    )
    given = ap.add_mutually_exclusive_group()
    given.add_argument(
        "--tempo-given",
        action="store_true",
        help="give the live path each render's first tempo, as a listener taps it (listen --tempo)",
    )
    given.add_argument(
        "--tapped",
        action="store_true",
        help="an operator taps each render's second to fifth beats, 20 ms off (listen --tap)",
    )
    given.add_argument(
        "--tapped-along",
        action="store_true",
        help="an operator taps every beat from the second, as people keep time "
        "(listen --tap, conducting)",
    )
    given.add_argument(
        "--counted-in",
        action="store_true",
        help="an operator taps four beats in a silence before the music; scored from its start, "
        "no warm-up (listen --tap --count-in 4)",
    )
    given.add_argument(
        "--counted-in-taps",
        action="store_true",
        help="as --counted-in, the taps alone: no --count-in, no move on the music's first beat",
    )
    given.add_argument(
        "--after-silence",
        type=float,
        metavar="S",
        help="each render after S s of silence, as a show's song comes after a pause; scored "
        "from the music's start plus the warm-up (--no-warm-up: from its start)",
    )
    ap.add_argument(
        "--block-ms",
        type=float,
        default=BLOCK_MS,
        help="hear each clip in blocks this long, as a sound card gives them (default 10)",
    )
    ap.add_argument(
        "--gain-db",
        type=float,
        default=0.0,
        help="change every clip's level by this many dB before it is heard, as a sound card's "
        "input gain does (the renders are at -33 to -45 dBFS RMS; mastered music -8 to -14)",
    )
    ap.add_argument(
        "--auto-gain",
        action="store_true",
        help="the live path hears every clip at one level, whatever --gain-db (listen --auto-gain)",
    )
    ap.add_argument(
        "--room",
        type=float,
        default=0.0,
        metavar="RT60",
        help="hear every clip as a microphone in a hall does: reverberation falling 60 dB in "
        "RT60 s (a theatre: 0.8-1.5), as loud as the direct sound, and pink noise 30 dB under "
        "the music (both paths)",
    )
    ap.add_argument(
        "--room-drr",
        type=float,
        default=ROOM_DRR_DB,
        metavar="DB",
        help="with --room: the direct sound this much louder than the reverberation (default 0)",
    )
    ap.add_argument(
        "--room-snr",
        type=float,
        default=ROOM_SNR_DB,
        metavar="DB",
        help="with --room: the hall's noise this much under the music (default 30)",
    )
    args = ap.parse_args(argv)
    BLOCK_MS = args.block_ms  # the processes forked for --jobs see it too
    GAIN_DB = args.gain_db
    ROOM_S, ROOM_DRR_DB, ROOM_SNR_DB = args.room, args.room_drr, args.room_snr
    AUTO_GAIN = args.auto_gain
    CONTROLLER = args.controller
    mode = (
        "tempo"
        if args.tempo_given
        else "taps"
        if args.tapped
        else "along"
        if args.tapped_along
        else "count"
        if args.counted_in
        else "count-taps"
        if args.counted_in_taps
        else f"after:{args.after_silence:g}"
        if args.after_silence
        else None
    )
    pieces = [p for group in SETS.values() for p in group] if args.set == "all" else SETS[args.set]
    if args.clip:
        pieces = [p for p in pieces if args.clip.lower() in p[0].lower()]
        if not pieces:
            raise SystemExit(f"live_timing: no clip in --set {args.set} matches {args.clip!r}")
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        jobs = [
            (name, factor, out / f"{k:03d}", mode, not args.no_warm_up)
            for k, (name, factor) in enumerate(pieces)
        ]
        if args.jobs > 1:
            import multiprocessing

            # one BLAS thread a process: two processes of two threads each on two cores run
            # slower than one process
            ctx = multiprocessing.get_context("fork")
            with ctx.Pool(args.jobs, initializer=_one_thread) as pool:
                rows = pool.map(_piece, jobs, chunksize=1)
        else:
            rows = [_piece(job) for job in jobs]
        sample = SET / "madmom" / "sample.wav"
        if sample.is_file() and args.set in ("all", "tuned") and not args.clip:
            text = (SET / "madmom" / "sample.beats").read_text().splitlines()
            beats = [float(x.split()[0]) for x in text if x.strip() and not x.startswith("#")]
            rows.append(("sample (real, 2.8 s)", run_clip(sample, beats)))
        sung = SET / "vocadito" / "vocadito_1.wav"
        if sung.is_file() and args.set in ("all", "tuned") and not args.clip:
            notes = {}
            for who in ("A1", "A2"):
                text = (SET / "vocadito" / f"vocadito_1_notes{who}.csv").read_text()
                notes[who] = sorted(float(x.split(",")[0]) for x in text.splitlines() if x.strip())
            for who, other in (("A1", "A2"), ("A2", "A1")):
                onsets = notes[who]
                r = run_clip(sung, onsets, end=onsets[-1], onsets=True)
                r["ceilings"] = ceilings(onsets, notes[other], r["warmup"], onsets[-1])
                rows.append((f"vocadito_1 (real singing, 33 s), against {who}'s note onsets", r))
        five = paced = None
        if not args.no_five_minutes:
            mid = to_midi(FIVE_MINUTES, out)
            wav = render(mid, out)
            five = run_clip(wav, ref_beats(mid, FIVE_MINUTES)[0], max_s=300.0)
            if args.paced:  # the same 5 minutes (run_clip cut them in a scratch folder)
                import soundfile as sf

                y, sr = sf.read(str(wav), dtype="float32", always_2d=True)
                cut = out / (wav.stem + "_cut.wav")
                sf.write(str(cut), y[: int(300.0 * sr)], sr)
                paced = run_paced(cut, out / "paced.jsonl")
    print(
        "| clip | warm-up | live at the annotated beat: mean / p95 (ms) | level kept | "
        "live at that level: mean / p95 (ms) | beats hit (70 ms) | tempo change followed "
        "after (beats) | offline level | offline: mean / p95 (ms) | offline: beats hit | "
        "beat contrast in the audio | beat lost (share of the time) | CPU (cores) | x real time |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    met = met_speed = 0

    def meets(lv) -> bool:  # a robot that seldom moves lands close on the few beats it takes:
        return lv["mean_ms"] <= 30 and lv["p95_ms"] <= 60 and lv["hit"] >= MIN_HIT  # most too

    for label, r in rows:
        la, lv, of = r["live_annotated"], r["live"], r["offline"]
        follow = "-" if lv["follow"] is None else str(lv["follow"])
        ok = meets(lv)
        met += ok
        met_speed += r["live_speed"] is not None and meets(r["live_speed"])
        print(
            f"| {label} | {r['warmup']:.0f} s | {la['mean_ms']:.1f} / {la['p95_ms']:.1f} | "
            f"{_level(r['level'])} | {'**' if ok else ''}{lv['mean_ms']:.1f} / "
            f"{lv['p95_ms']:.1f}{'**' if ok else ''} | {lv['hit']:.2f} | {follow} | "
            f"{_level(r['offline_level'])} | {of['mean_ms']:.1f} / {of['p95_ms']:.1f} | "
            f"{of['hit']:.2f} | {r['contrast']:.2f} | {r['lost_share']:.2f} | "
            f"{r['cpu_per_s']:.3f} | {r['x_real_time']:.0f} |"
        )
    for label, r in rows:
        if r["chance"] is not None:
            print(
                f"\n{label}: landings at random times would score {r['chance']['mean_ms']:.0f} / "
                f"{r['chance']['p95_ms']:.0f} ms"
            )
        for what, c in r.get("ceilings", {}).items():
            print(
                f"  {what}, on the same terms: {c['mean_ms']:.1f} / {c['p95_ms']:.1f} ms, "
                f"{c['hit']:.2f} of the onsets hit"
            )
    firsts = [r["first_beat"] for label, r in rows if "real" not in label and "first_beat" in r]
    if mode in ("count", "count-taps") and firsts:
        on = [abs(e) * 1e3 for e in firsts if e is not None]
        print(
            f"\nthe music's first beat after the count: landed on in {len(on)} of {len(firsts)} "
            f"renders"
            + (
                f", |asynchrony| median {statistics.median(on):.1f} ms, "
                f"p95 {sorted(on)[int(0.95 * (len(on) - 1))]:.1f} ms, within 30 ms in "
                f"{sum(x <= 30 for x in on)}"
                if on
                else ""
            )
        )
    changes = [r for _label, r in rows if r["change"] is not None]
    speed = CONTROLLER == "ssc32"  # the speed-limit timing: SSC-32 group moves only
    print(
        f"\nclips within 30 ms mean and 60 ms p95 (at the level kept), with at least "
        f"{MIN_HIT:.0%} of their beats landed on: {met} of {len(rows)} (the servo model, "
        f"{CONTROLLER}: the {Path(ROBOT_OF[CONTROLLER]).stem.upper()}'s moves as its emulator "
        "decoded them)"
        + (
            f"; {met_speed} with the moves timed at the speed limit alone (no acceleration: how "
            "the benchmark and the listener timed them until December 2026)"
            if speed
            else ""
        )
    )
    if changes:
        within = sum(1 for r in changes if r["live"]["follow"] <= 4)
        off_within = sum(1 for r in changes if r["offline"]["follow"] <= 4)
        print(
            f"tempo changes followed within 4 beats: live {within} of {len(changes)}, "
            f"offline {off_within} of {len(changes)}"
        )
    renders = [r for label, r in rows if "real" not in label]
    if renders:
        print(
            f"renders, median over clips: live "
            f"{statistics.median(r['live']['mean_ms'] for r in renders):.1f} ms "
            f"(p95 {statistics.median(r['live']['p95_ms'] for r in renders):.1f}), offline "
            f"{statistics.median(r['offline']['mean_ms'] for r in renders):.1f} ms "
            f"(p95 {statistics.median(r['offline']['p95_ms'] for r in renders):.1f})"
            + (
                f"; live at the speed limit alone "
                f"{statistics.median(r['live_speed']['mean_ms'] for r in renders):.1f} ms "
                f"(p95 {statistics.median(r['live_speed']['p95_ms'] for r in renders):.1f})"
                if speed
                else ""
            )
        )
        late = [r["live"]["late_ms"] for r in renders if not math.isnan(r["live"]["late_ms"])]
        if len(late) > 1:  # one clip (``--clip``) has no spread to tell
            q = statistics.quantiles(late, n=10)
            print(
                f"renders, the landings within 70 ms of a beat: median {statistics.median(late):+.1f}"
                f" ms late (clips' medians; 10th-90th percentile {q[0]:+.1f} to {q[-1]:+.1f})"
            )
    if five is not None:
        print(
            f"5-minute render ({FIVE_MINUTES}, {five['duration_s']:.0f} s): "
            f"{five['cpu_per_s']:.3f} of a core, {five['x_real_time']:.0f}x real time"
        )
    if paced is not None:
        print(
            f"the same at real-time pace, the whole `melomotion listen` command: {paced[0]:.1f} s "
            f"CPU over {paced[1]:.1f} s, {paced[0] / paced[1]:.3f} of a core"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
