"""Listening: the robot dances to audio as it arrives, its moves landing on the predicted beats.

**Causal analysis.** The audio (a sound-card input, or a recording streamed through the same code)
is cut into BeatNet's frames as the samples come in (:class:`BeatStream`): 1,411-sample frames every
441 samples at 22,050 Hz, each ready once its last sample has arrived, so the stated latency is half
a frame, 32 ms, past the frame's centre. The network's LSTM is causal and keeps its state from frame
to frame; heard as it comes (``BeatStream(level=False)``), its activations equal the offline ones
(:func:`melomotion.music.beat_model.activations`) frame for frame. Loudness is the RMS of each hop.
**Onsets** come from the same frames' spectral flux with no look-ahead (:meth:`LiveDance._onset`),
and the **melody's pitch** from YIN on each frame (:func:`yin`), read in the 100 ms after each
onset; its place in the last 8 s's range of pitches is the melody's height. On the real annotated
clips (``benchmarks/real_audio.py``): onset F 0.889 (excerpt), 0.909 (piano), 0.699 / 0.784
(singing, two annotators), a mean of 0.847 against 0.871 for the offline neural analyzer and 0.741
for librosa's offline defaults (with ``--auto-gain``, below, 0.814: the excerpt, a mastered
recording, is heard 11 dB quieter and 11 of its 15 onsets are found, 0.800); the singing's melody
(onset within 50 ms, pitch within 50 cents) note F 0.583 / 0.667 against the offline analyzer's
0.500 / 0.558.

**The input's level** (:meth:`BeatStream._gain`): a sound card's gain sets it, and the network does
not hear the same music at another level (its features are ``log10(1 + |X|)``, nearly linear where
the spectrum is small): the rag heard 6 dB quieter was danced half a beat off, by the live path and
by the offline tracker alike, and at +12 dB on the beat; a hornpipe danced half a beat off on the
benchmark was danced on it 10 dB louder (``benchmarks/live_timing.py --gain-db``). With ``listen
--auto-gain`` (:attr:`LiveDance.auto_gain`) the spectrum is heard at ``LEVEL_REF_DB`` (-29.5 dBFS):
each frame's magnitudes times the gain that brings the input's level there, the level the mean power
of the loudest ``LEVEL_TOP`` (40) frames of the last ``LEVEL_S`` (8 s), the same frames at any input
level; within ``LEVEL_RANGE_DB`` (30 dB) either way, following a change by at most ``LEVEL_SLEW_DB``
(0.1 dB) a frame, but at once over the music's first half-second after 8 s of silence. The level
chosen is where the renders the analysis was built on are heard (their loudest frames at -38 to -28
dBFS; FluidSynth's default gain). Silence, rest and the loudness of the moves still read the input's
own level; under ``QUIET_INPUT_DB`` (-40 dBFS) at its loudest, ``melomotion listen`` says to raise
the gain (under -50 dBFS all is silence); it says the input's level either way. On the 247 renders
at their own levels 177 meet 30 / 60 ms and 179 of 233 changes are followed (heard as they came, the
default, 178 and 180: 6 gained and 7 lost, fiddle tunes whose beat no rhythm tells from the eighth
between, the eighth the network favours moving with the level); 6 dB quieter (``--gain-db -6``) 177
and 179 again, where as they came only 157 and 161 did. It is not the default yet: five tests that
hold a tune's dancing (a clog's held notes, two jigs tapped along, a reel counted in, a jig's long
notes four beats apart) fail with it, those tunes among the ones it moves at their own level. The
singing: 135.4 / 482.0 ms (136.3 / 481.1). A gain moving by 0.1 dB a frame raised every band's log
by 0.005 a frame, flux enough to lose the singing's beat for 61 % of it: the flux is taken against
the frame before heard with this frame's gain.

**A note ringing under the next** (:meth:`BeatStream.pitch_under`, :meth:`LiveDance._ringing`): in
a hall, or under a piano's sustain, the note before still sounds as the next begins, and YIN on the
frame finds no pitch, or the two notes' common undertone (A4 ringing under E4: A2, of which both
are partials). Where one line is heard in the frames alone (``RING_OWN``: 8 of the last 16 onsets
with a pitch YIN found there) and the last pitch was heard at most ``RING_S`` (1 s) before the
onset, each of the onset's frames is heard again with that note cancelled, the frame less itself
delayed by the note's period (de Cheveigne's cancellation model, 1993), and the pitch left, where
YIN finds one clear, is the frame's; where less than ``RING_LEFT_DB`` (-20 dB) of the frame's power
is left, nothing but that note sounded. The gate keeps a quartet's voices from being cancelled into
a line: in the first 45 s of K. 80 no onset has a pitch YIN alone does not give it (27 of them),
where without the gate 54 would. On a hornpipe nothing was chosen on (a test), 220 of 226 onsets
have their note's pitch dry, where YIN alone gave 157 (the piano's notes ring on), and 174 of 235
in a 1 s hall (115). On the benchmark's renders (``benchmarks/live_timing.py``) dry, 179 meet 30 /
60 ms and 182 of 233 changes are followed (178 and 180 without); in a 1 s hall at its critical
distance (``--room 1.0``) 144 and 149 (140 and 141), the one-line rules heard again there, where a
third of the onsets had lost their pitch to the note before; 5 dB over a 0.6 s hall, 165 and 173
(164 and 174).

**Tempo and beat phase online** (:class:`OnlineBeats`): the forward (filtering) pass of the same
beat-pointer model the offline decoder searches (Krebs, Boeck and Widmer 2015; beats only, no
bar), on the activations interpolated to 100 frames a second (tempo steps half as coarse as at
50; measured on renders: better on a string quartet and a chorale, a few ms worse on a rag): a
state is a beat interval (28..109 frames, 55..215 bpm) and the frames since the beat; the
tempo may change only where a beat starts, with probability ``exp(-100 |ratio - 1|)``; the first
1/16 of a beat observes the beat probability, the rest the "neither" share. After each frame the
next beat is ``now + j / 100`` s, ``j`` the likeliest number of frames to it: the posterior
summed over the tempi (and over 20 ms either side), so states of neighbouring tempi that agree
on the beat's time count together (on the renders of ``benchmarks/live_timing.py`` this is
3-6 ms closer than the single likeliest state on the clips it tracks). The forward
pass is what a live tracker can know (no look-ahead); as more frames come the prediction of a
beat is refined until the move for it leaves.

**The bass's onsets in the observation** (:meth:`LiveDance._observation`): the tracker observes
the network's beat probability with ``BASS_SHARE`` (0.4) of it replaced by the onset strength of
the bass, the spectral flux of the filterbank's bands centred below 120 Hz over its largest in
the last 4 s: low-frequency onsets mark the beat where a melody's syncopations and ornaments
blur it (Goto, "An audio-based real-time beat tracking system for music with or without
drum-sounds", JNMR 30(2), 2001, whose tracker weighs onsets found in the bass and bass-drum
range). The activations kept for the beat's salience (below) are the network's own.

**A tempered observation** (:meth:`OnlineBeats.filter`): each frame's observation likelihood is
raised to ``OBS_POWER`` (0.8) before it weighs the states, as speech recognisers scale their
acoustic likelihoods against the transition model. The frames are not independent evidence
(the network's activations are smooth over several frames, and a phrase of syncopations
repeats the same off-beat peaks), so their product over-counts them; tempered, the posterior
commits less to a run of off-beat peaks, and after a tempo change the new tempo takes over
sooner.

**Two tempo models** (:class:`TwoTempoBeats`): a stiff tempo holds the phase steady (a tempo
that may wander lets the beat drift ahead and behind, and lets an accompaniment's off-beats
pull it over), a supple one follows a tempo change; one tracker cannot do both (one at
lambda 200-250 instead of 100: 2 more of the seven tuned clips within 30 / 60 ms, 1-2 fewer of
their tempo changes followed).
So two forward passes run on the same observations, at ``TEMPO_LAMBDAS`` (100, the offline
decoder's, and 250), and the next beat is the argmax of their time-to-beat marginals averaged
with weights ``sigmoid(d / MODEL_TEMPER)``, ``d`` the difference of their log predictive
likelihoods (each frame's normaliser) summed over the last ``MODEL_WINDOW_S`` (4 s): the model
that has lately predicted the music better leads, as in multiple-model adaptive estimation
(Magill, "Optimal adaptive estimation of sampled stochastic processes", IEEE Trans. Automatic
Control 10(4), 1965), over a window so that it can change its mind. While the tempo holds the
stiff one leads; within two beats of a tempo change the supple one does. **The two mix**, as
interacting multiple models do (Blom and Bar-Shalom, "The interacting multiple model algorithm
for systems with Markovian switching coefficients", IEEE Trans. Automatic Control 33(8),
1988): before each frame each model's posterior is mixed with the other's in the share the
music is likely to have switched to it, ``MODEL_SWITCH`` (0.001 a frame) weighed by the
models' weights (the windowed ones above, standing for the models' probabilities). A model
far behind takes up the leader's posterior quickly (a tenth a frame at weight 0.99), two that
agree hardly mix. Unmixed, the stiff model, once a tempo change had left it drifting, kept
its own posterior while the weights hovered near even, and the predicted beat flipped between
the two (Haydn op. 1/1: no move for 2.2 s, the change followed after 15 beats; mixed, 7).
Chosen among 0.0003, 0.001, 0.003 and 0.01 on the tuned clips and thirty fresh and dotted
tunes: at 0.001, 15 of those thirty tempo changes followed within 4 beats instead of 13; the
clips of the first seventeen that met still meet, as close or closer (Haydn op. 1/1 19.9 to
17.7 ms mean), the bundled Beethoven 5 render lands 33.6 to 39.1 ms mean (it met neither way,
its p95 95 ms); on ten dotted hornpipes it had not seen, the same tunes met 30 / 60 ms
and the same number of changes were followed, a few landing closer (Old Tanglefoot 14.0 to
13.1 ms).

**A held tempo** (``hold`` in :meth:`OnlineBeats.filter`): once the beat has been heard and danced
to for ``TEMPO_HOLD_AFTER_S`` (6 s; not while resting or lost), each frame the states whose tempo
is more than ``TEMPO_BAND`` (1.2) from the posterior's mean (in log interval) keep only
``TEMPO_DAMP`` (0.95) of their mass. Every state of every tempo carries some posterior, and a
passage whose off-beat peaks fit a rival pulse better than the beat (a rag's syncopations, three
sixteenths apart: 3/4 of the beat) lifts it by orders of magnitude in a few seconds; damped, a
rival far from the held tempo must out-predict it by more than the damping to take over. A 10 %
tempo change stays inside the band; a real change by a third, where the old beat no longer
sounds, is still taken within about 2 s; silence or a lost beat releases the hold, so the next
song starts free.

**Long notes are accented** (:meth:`LiveDance._accent`): a note that sounds on with no other
onset for ``LONG_NOTE_S`` (0.25 s) after it is a long note, and a beat is likelier on it than on
a short one: the durational accent of rhythm perception (Povel and Essens, "Perception of
temporal patterns", Music Perception 2(4), 1985; Parncutt, "A perceptual model of pulse salience
and metrical accent in musical rhythms", Music Perception 11(4), 1994: a tone is the more
accented the longer the interval after it). The evidence comes ``LONG_NOTE_S`` late, when the
note is known to be long, and is applied then to the states that had a beat within
``ACCENT_WIN_S`` (30 ms) of its onset (in the beat-pointer model a state's phase then is its
phase now less the frames since), as a likelihood ratio of ``ACCENT_GAIN`` (3). A dotted rhythm's
short notes sound as often as its long ones, one sixteenth before each beat, and the network's
activation peaks on them as much: without the accent the hornpipe was danced a sixteenth early
for seconds at a time (63.6 / 138 ms), with it it lands at 4.2 / 10.6 ms. Where notes come no
further apart than 0.25 s (running sixteenths, an accompaniment's chords) nothing is accented.
Chosen on the seven tuned clips (gains 1.3-4, 0.22-0.3 s, windows 20-40 ms; a penalty on the
short notes added nothing); the hornpipe gains at every gain from 2.5 on, Der Lindenbaum's
introduction is danced on the beat only at 0.25 s (its p95 107 ms at 0.22 and at 0.27-0.3 s).
On fresh tunes, added to the benchmark afterwards, it helped less: three dotted hornpipes
landed 10-27 ms closer (mean) but stayed at 57-67 / 131 ms, the warm-up still locking on the
short notes for half the tune, where their renders' short notes peak well above the long ones
(0.80 against 0.56). A larger gain for every long note costs the tuned clips (4 already: Haydn
op. 1/1's tempo change followed after 13 beats, the Beethoven 5 render's beat lost 61 % of the
time). So **a regular long note** weighs more: one a beat or two (at the tempo heard, to within
``ACCENT_TOL_S``, 30 ms) after one of the last ``ACCENT_RECALL`` (4) long notes has
``ACCENT_GAIN_REGULAR`` (20); in Povel and Essens's clock model, accents that recur at the clock's
period are what induce it (four beats on too: ``ACCENT_BEATS``, below). Judged on dotted hornpipes
no setting had seen (the benchmark's ``DOTTED``): the first ten met 30 / 60 ms 2 of 10 with the lone
accent, 5 with a regular gain of 8; the next ten 3, 4 and 8 of 10 at none, 8 and 20. On all thirty
fresh and dotted tunes, 15 meets 15 and 20 meets 18, and on the tuned clips 15 costs nothing while
20 costs Haydn op. 1/1 its tempo change (followed after 15 beats, not 7: one move lands 353 ms
early in it; it met neither way) and nothing else; 20 was kept. A long note is regular too
when it comes as far after the last long note as that came after the one before (a pulse of
long notes, at a beat's tempo), whatever the tracker's tempo: after a tempo change the
network's activation peaks on the short notes for a few beats, and the long notes, no longer
a beat apart at the tempo heard, were lone ones just when they were needed. On the thirty
fresh and dotted tunes this follows 13 of their 30 tempo changes within 4 beats instead of 6
and changes no clip's 30 / 60 ms; on ten more dotted hornpipes that neither rule had seen
(``DOTTED``'s last ten) it follows 9 of 10 instead of 6, and both ways 8 of the 10 meet
30 / 60 ms (the offline analyzer: none). **A run of regular long notes** weighs more still:
from the ``ACCENT_STREAK``-th (2nd) regular long note in a row, ``ACCENT_GAIN_STREAK`` (80).
In some hornpipes' renders the network takes the short notes for the beat (Old Tanglefoot:
its activation 0.9 at them, 0.3 at the long notes), and 20 a beat did not outweigh that in
the first 12 s; 80 for every regular long note did, but cost Haydn op. 1/1 its tempo change
(a move 353 ms early, then the beat "not clear" for 8 s) and the Beethoven 5 render, whose
regular long notes come singly, where a hornpipe's come one after another (Povel and
Essens's clock again: accents that keep recurring at its period). Chosen on the tuned clips,
the thirty fresh and dotted tunes and ten more dotted hornpipes (80 or 200 from the 2nd or
3rd in a row; 80 and 200 from the 2nd alike on the ten, 9 of them met instead of 4; 200 cost
the even Admiral's Hornpipe 3.6 to 13.4 ms), and judged, with the mixing above, on eleven
more no setting had seen: 7 of 11 met 30 / 60 ms instead of 4, 6 of their 11 tempo changes
were followed within 4 beats instead of 5; the tuned clips as with the mixing alone. Cost:
the Rialto Hornpipe, which failed either way, lost its beat to the off-beat (hit 0.35 to
0.05). Limit: long notes that recur on the off-beat are taken for the beat, as a listener
might. **In a run, the short note before a long one is no beat**: from a run's first long
note, the onset just before it, if it came at most ``SHORT_BEFORE`` (0.35) of a beat before
(a dotted rhythm's short note, not an even rhythm's note half a beat before), is made
``SHORT_PENALTY`` (30) times less likely a beat, at its own onset. In Povel and Essens's rule
a two-tone cluster is accented on its second tone, not its first. Where the network hears
the short notes as the beat far more strongly than 80 a beat outweighs (the Dick Sands and
Locker's Hornpipes: 0.9 at them, 0.15-0.5 at the long notes), the robot danced the short
notes for half the tune (20.9 / 131 and 44.3 / 131 ms); with the penalty, 3.8 / 10.5 and
5.3 / 10.6. Chosen on the clips above (at a bound of half a beat, 10 and 100 met the same
clips, and both cost the even Admiral's Hornpipe, whose note before a long one is half a beat
before it, 3.6 to 40.3 ms or more; 30 at 0.35 costs it nothing), with the salience rule
below: 59 of their 75 renders met 30 / 60 ms instead of 55, none fewer. Judged on twenty
clogs and strathspeys that no setting had seen (the benchmark's ``DANCES``): 17 of 20 met
either way, three landed closer (Dick Carrol's Clog 10.5 / 17.6 ms on 0.84 of its beats to
9.1 / 10.4 on 0.97), none further. **A pulse's tempo is told** to the tracker: where the
long notes make a pulse the tracker's tempo has not caught up with (above; two gaps equal to
within ``PULSE_TOL_S``, 45 ms, as each onset is known only to a 20 ms frame), the states
whose beat interval is within ``PULSE_TEMPO_TOL`` (4 %) of the pulse's, with a beat at its
last note, are weighed by ``PULSE_GAIN`` (300). The beat-pointer model changes tempo only
at a beat, at ``exp(-100 |ratio - 1|)``, a 10 % step 4.5e-5 in the supple model, and after a
tempo change the network's activation lags for about 2 s: the beat drifted late by the old
tempo's 45 ms a beat, five beats long, before it jumped (the Fantastic, Golden Tresses, St.
Botolph, Norton's Favourite Hornpipes). This is tempo induction from the intervals between
accented onsets (Dixon, "Automatic extraction of tempo and beat from expressive
performances", JNMR 30(1), 2001), on the long notes only. Chosen on the 75 renders above
(gains 30 and 300, tolerances 2 and 4 %): 52 of their 71 tempo changes followed within 4
beats instead of 46 (the tolerance of 45 ms alone: 47), 60 met 30 / 60 ms instead of 59 (the
Fred Wilson's Hornpipe, 11.2 / 82.4 to 8.7 / 52.7 ms), the National Guards' change followed
at once, not after 15 beats. Judged on the twenty clogs and strathspeys: 12 of their 20
changes followed within 4 beats either way, two sooner (Bernado's Favourite Clog after 0
beats, not 4), the same 17 met. (Those figures, and all above, were measured against the
benchmark's first reference grid, which lay an eighth or a sixteenth off the notes of ten tunes
after their repeats; ``benchmarks/live_timing.py``. Against the bars' own beats the same code
meets 30 / 60 ms on 61 of the 75 and 17 of the 20, and follows 53 and 13 of their changes.)
**A melody's note longer than the one before it is a long note sooner**
(:meth:`LiveDance._long_after`): after ``LONG_RATIO`` (1.6) times the interval before it, never
under ``LONG_MIN_S`` (0.12 s), where at least ``VOICED_SHARE`` (half) of the last
``VOICED_RECENT`` (16) onsets had a pitch. Durational accent is relative (Povel and Essens:
the second tone of a two-tone cluster; Parncutt: the interval after a tone against its
neighbours'): a 2/4 tune written in dotted sixteenths has long notes of 0.19 s, which
``LONG_NOTE_S`` never took for long ones, and its eighths, 0.25 s, only just (0.23 s after a
10 % change: never); a dotted eighth's long note was known 0.25 s after its onset, now 0.2 s.
Where few onsets have a pitch (35 % of Haydn op. 1/1's, against 70-82 % in the fiddle tunes)
the intervals between onsets interleave the voices, half of them 40-80 ms, and without the
gate the rule cost Haydn its 30 / 60 ms (23.5 / 87.9 ms, its change followed after 14 beats);
gated instead by the long note being regular, the gain was lost. Chosen on the 75 renders
(ratios 2 and 1.6): 61 meet either way and 53 of 71 changes are followed within 4 beats
either way, 22 sooner, 2 later (Haydn 17.6 / 41.3 to 20.3 / 58.3 ms). Judged on the twenty
dances, seen before but not by this rule: 18 meet instead of 17 (Bob Taylor's Clog, 2/4 in
sixteenths, 32.7 / 156 to 6.1 / 10.7 ms), 15 changes followed instead of 13; and on twelve
more clogs and strathspeys no setting had seen (``LATER_DANCES``): 10 of 12 meet either way,
7 changes followed instead of 5 (the Empress Clog after 3 beats, not 6), none later.
**A changed tempo heard in the intervals between onsets** (:meth:`LiveDance._interval_heard`):
after a tempo change the network's activation fades for a few beats (the Lass with the Yellow
Coatee, 10 % faster: 0.94 at the beat before, 0.1-0.4 at the five after) and a strathspey's long
notes, broken by its Scotch snaps, make no pulse, so the beat drifted late by the old tempo's
45 ms a beat for five beats; yet its onsets were already a new beat apart. At each onset, of
every pair of the onsets of the last ``IOI_WINDOW_S`` (1.5 s) or ``IOI_WINDOW_BEATS`` (3) beats,
those within ``IOI_TOL_S`` (25 ms) of an interval or of twice it count for it (tempo induction
from the intervals between all onsets, not only successive ones: Dixon 2001, above); where the
interval 5-15 % (``IOI_NEAR``, ``IOI_FAR``) from the tracker's that most count for has at least
``IOI_MIN_PAIRS`` (3), at least ``IOI_RATIO`` (2) times as many as the tracker's own interval
and one more, and the one heard at the onset before agrees to within ``PULSE_TEMPO_TOL``, the
states at it are weighed by ``IOI_GAIN`` (30), whatever their phase: the phase stays the
network's and the long notes'. Only where one line is heard (the pitch gate of the long note
longer than the one before it). Twice the interval counts too: a strathspey's 1.25-beat
intervals (from its 0.75 to the next 2.0), 10 % faster, are 13.6 % slower than the old beat,
and alone outnumbered the new beat's. Chosen on the 75 renders and the twenty dances, the idea
taken from one of the later dances (the Lass), so both later sets have seen it: on all onsets,
not gated, the rule cost Haydn op. 1/1 its 30 / 60 ms (36.2 / 154 ms: its interleaved voices
at 60 bpm give three pairs by chance in 1.5 s), gated 23.3 / 67.3, confirmed by the onset before
20.9 / 63.2, in a window of 3 beats too 20.3 / 58.3 (before: 20.4 / 58.3; its change followed
after 10 beats, not 7); gains 30 and 300 alike; twice the mean count over the tempi tried
kept Haydn's 7 beats but lost two changes on the renders. The 75 renders: 62 meet 30 / 60 ms
instead of 61 (the Vendome Hornpipe 39.0 / 157 to 5.7 / 10.7 ms), 58 of their 71 tempo changes
are followed within 4 beats instead of 53; the twenty dances 18 meet either way, 16 changes
followed instead of 15; the twelve later ones 12 meet instead of 10 (Lady Louden's 16.1 / 100.5
to 5.3 / 27.2 ms, the Lass 10.7 / 72.7 to 5.1 / 11.1), 10 followed instead of 7. Judged on
twenty more clogs and strathspeys that nothing had seen (``NEXT_DANCES``): 17 of 20 meet instead
of 15 (Lord Byron's Favourite 10.2 / 61.7 to 7.0 / 33.2 ms, Miss Stuart's 13.3 / 65.1 to 11.2 /
40.0), 17 of their 20 changes followed within 4 beats instead of 12, none later, none further.
**Its beat where the pairs' onsets fall**: where nearly every onset has a pitch
(``IOI_PHASE_VOICED``, 14 of the last 16), the states at the tempo heard are weighed by
``IOI_PHASE_GAIN`` (3000) times the square of the share of the pairs' onsets (those that lie
the interval, or twice it, from another) on one of their beats, not by 30 at every phase. When
the tempo is first told the tracker, late by the old tempo, still expects the beat it has
already missed, and the states at the new tempo that already have the beat just heard hold
almost none of the mass (Lord Alexander Gordon's Strathspey, 10 % faster: 1 % in the supple
model, most of it at a phase 50 ms on), so at every phase, at 30 or 300, the tracker followed
only when the network next marked a beat, a move after the old beat landing 201 ms late. The
square, and the stricter gate, keep the rule off where the pairs' onsets lie on every
sixteenth (Bob Taylor's Clog, 2/4: a beat a bar later danced on the off-beat, 6.8 / 19.0 to
16.4 / 65.2 ms) and where the voices interleave (Haydn op. 1/1, 13 of 16 onsets with a pitch at
most when it is told, 20.3 / 58.3 to 21.8 / 66.8 ms without the gate). Chosen on the 127
renders of the sets above: 110 meet 30 / 60 ms instead of 109 (Lord Alexander Gordon's 11.6 /
68.1 to 7.8 / 33.0 ms), 102 of their 123 tempo changes are followed within 4 beats instead of
101, 15 sooner (Madame Del Caro's Hornpipe and Lady Mary Ramsay's Strathspey at once, not after
3 beats), 2 later (Mr Worthland's 4 to 5, the 7th Regiment Reel, which misses either way, 22
to 31). Judged on the last ten clogs and strathspeys (``LAST_DANCES``) and on the
twenty next dances 10 % slower, not faster (``SLOWER``), which nothing had seen: the same to
the millisecond (10 of 10 and 16 of 20 meet; 8 of 10 and 19 of 20 changes followed). Both of
the last strathspeys are told the tempo, at their beat, within three beats, but were followed
after 6: a move whose lead grew at the last frame (a higher note heard) passed over a beat. The
move shortened instead (``SHORTEN_MIN``, below; one value, not tuned), added after that and
built on Sandy Buchanan's alone, follows both after 3 beats, and on the clips it was not built
on: 127 renders 110 meet as before, 111 of 123 changes followed within 4 beats instead of 102
(the twenty dances 20 of 20, the twelve later ones 12 of 12, Bonnie Lassie after 3 beats, not
11, the Centennial Hornpipe 3, not 9), the slower twenty unchanged (16 meet, 19 followed).

All five were chosen on the first seven clips of ``benchmarks/live_timing.py`` (bass bands
below 120 Hz against 170, 235 and 360 Hz; shares 0.2-0.5; powers 0.6-1; one tracker at 50-500,
a heavy-tailed tempo change, two or three trackers by a switch or weighted, windows 2-8 s,
tempering 1-8; bands 1.15-1.3 and damping 0.8-0.95, all alike), then measured on all.
Against one untempered tracker with 0.3 of the bass (the previous release): clips within
30 / 60 ms (with at least 80 % of their beats landed on) 6 to 10 of 17 (Maple Leaf Rag with
its tempo change 34.7 / 112 ms on every other beat to 6.8 / 14.5 on every beat, Haydn op. 1/1
25.7 / 90.4 to 17.4 / 45.7, Der Lindenbaum 43.2 / 249 to 16.1 / 52.6, the bundled Beethoven 5
render, whose beat was lost, 19.6 / 36.7 on every second beat); 10 % tempo changes followed
within 4 beats 5 to 7 of 10 (offline: 6); the seven held-out clips: within 1 ms of before on
the four they follow, 4 of 6 changes followed as before. The first minute of the rag rendered
at 22,050 Hz with FluidR3, where the network alone puts moves on the wrong beats (21 / 213 ms
mean / p95), lands at 5 / 5 ms. The long notes' accent, added last (figures above): the
median over the renders 15.4 / 32.0 to 10.0 / 20.1 ms, still 10 of 17 within 30 / 60 ms (the
hornpipe met, the bundled Beethoven 5 not: of its ten landings after the warm-up one more is
danced, on the excerpt's last chord, which sounds off the score's beats, 154 ms from the
nearest); the solo singing hits 0.41 of its onsets instead of 0.25, at 111 / 445 ms instead of
102 / 245 (A1). The regular long notes, added after that: 36 of the benchmark's 57 clips meet
30 / 60 ms (the first 17: 10, as before), 28 of its 50 tempo changes are followed within 4
beats (offline 17), the median over the renders is 7.0 / 16.7 ms (offline 92.3 / 132.9); the
solo singing hits 0.50 of its onsets, at 143 / 489 ms (A1). The models' mixing and the runs
of long notes, added after that, with twenty-one more dotted hornpipes in the benchmark: 55 of
its 78 clips meet 30 / 60 ms (the first 17: 10, as before; the 10 fresh: 7; the 51 dotted:
38), 45 of its 71 tempo changes are followed within 4 beats (offline 22), the median over the
renders is 5.5 / 10.7 ms (offline 97.9 / 134.3); the solo singing as before. The short
note's penalty, the salience of regular long notes and the pulse's tempo, added after that,
with the twenty clogs and strathspeys in the benchmark: 77 of its 98 clips meet 30 / 60 ms
(the same 78 as before: 60, 55 before; the first 17: the same 10; the 51 dotted: 43, 38
before; the 20 dances: 17), 64 of its 91 tempo changes are followed within 4 beats (the 71
as before: 52, 45 before; offline 31 of 91), the median over the renders is 4.7 / 10.7 ms
(offline 93.9 / 131.5); the solo singing 145.5 / 488 ms against A1 (142.6 / 489). The
benchmark's reference counted in each bar, and the long note longer than the one before it,
added after that, with twelve more clogs and strathspeys: 89 of its 110 clips meet 30 / 60 ms
(the 98 before: 79; the first 17: the same 10; the 51 dotted: 44; the 20 dances: 18; the 12
later dances: 10), 75 of its 103 tempo changes are followed within 4 beats (offline 32), the
median over the renders is 4.5 / 10.7 ms (offline 95.2 / 138.2); the solo singing 145.1 /
488 ms against A1. The changed tempo heard in the intervals between onsets, added after that,
with twenty more clogs and strathspeys: 109 of its 130 clips meet 30 / 60 ms (the 110 before:
92; the first 17: the same 10; the 51 dotted: 45; the 20 dances: 18; the 12 later dances: 12;
the 20 next dances: 17), 101 of its 123 tempo changes are followed within 4 beats (the 103
before: 84; offline 38 of 123), the median over the renders is 4.3 / 10.7 ms (offline 93.7 /
136.9); the solo singing as before. The beat placed where the pairs' onsets fall and the move
shortened, added after that, with ten more clogs and strathspeys and the twenty next dances 10 %
slower: 136 of its 160 clips meet 30 / 60 ms (the 130 before: 110), 140 of its 153 tempo changes are
followed within 4 beats (the 123 before: 111). Still failing: the General MIDI string renders, where
the audio hardly marks a beat; seven 2/4 fiddle tunes written in sixteenths (Albemarle, Aspinwall,
Buckley's, Columbia, Norfolk, Red Cross, the 7th Regiment Reel), danced on the off-beat or on the
short notes: their long notes come on the beat and on the half-beat after it alike, and the eighths
that mark the beat are too few (in the Aspinwall's the network's activation is 0.05 at the beats and
0.73 at the half-beats, where its triplets start, medians over 8-16 s: far more than the long notes'
accents outweigh); Souvenir de Venice and Clear the Track (a bar written an eighth short: the robot
takes 3.5 s to find the beat again); and five strathspeys of forty by a few beats each (Jarnovich's,
42d, whose bar written a 32nd short the robot finds again only after four beats, Mr Worthland's,
Push About the Jorum), and of the slower twenty, two (Miss Stuart's and Mr Worthland's
strathspeys; Push About the Jorum and the Monarch Clog too, until the held note's rule, below).
Tried for them and rejected, on all or part of the 157 renders: a jump of the phase, each frame a
share of every state's mass moved to the same tempo a quarter, a third, a half, two thirds or three
quarters of a beat on (a bar written short moves the beat so; the tracker's tempo transitions
cannot), at 1e-4 a frame the robot stops dancing on six of ten clips, at 1e-5 Clear the Track meets
30 / 60 ms (14.4 / 52.8) but the rag's syncopations pull it off its beat (6.7 / 13.9 to 33.0 / 225;
at 1e-6, 21.5 / 222), and where it is allowed only while one line is heard the strathspeys' snaps
do (of twenty-four clips one met more, four fewer: Lord Alexander Gordon's 7.8 / 33.0 to 60.3 /
250); the network's observation tempered further where one line is heard (powers 0.5 and 0.3
instead of 0.8): 14 of 28 clips to 13 and 12, the Admiral's lost. The 2/4 tunes' regular long notes
(the accents above) fall on the beat and on the half-beat alike in six of the seven (Red Cross 35
and 31); only the Aspinwall's lean to the beat (35 to 8). In the scores of the fresh and dotted
tunes (sixty), the interval after a note on the beat is the larger in 52 of them, by 0.1-3.0
semitones (0.9, the median difference over the sixty): a cue far weaker than the network's off-beat
peaks.

**A held note says nothing of the beat** (:meth:`LiveDance._observation`): while one line is heard
(:meth:`LiveDance._one_line`) and its note has been held for more than ``HELD_BEATS`` (one) beat at
the tempo heard, with no onset since, and it still sounds (within ``HELD_SOUNDING_DB``, 20 dB, of
its attack's level), each frame is observed as ``1 / OBS_LAMBDA``, which weighs every state alike:
the tracker keeps its tempo and phase through the note, as a filter does with a missing observation,
instead of taking the network's peaks there, which no note marks (the Monarch Clog 10 % slower: the
beats after its held notes at 44.2-45.2 s landed up to 175 ms late, 11.9 / 94.4 ms; with the rule
10.1 / 54.4). Built on that clip, at one beat (0.6 of a beat, the other value tried on 26 clips, put
Push About the Jorum off its beat): on the 157 renders 138 meet 30 / 60 ms instead of 136 (the
Monarch Clog and Push About the Jorum, both slower), none fewer, 140 of 153 tempo changes followed
as before; on twenty reels and jigs nothing had seen (``REELS_JIGS``), the same 3 of 20 and 4 of 19
(within 4 ms of before on each). Those twenty fail for other reasons: the jigs' 6/8 is danced at two
eighths, 120 beats a minute, a level the music does not have (at its dotted quarters, 80, it would
be), the reels' even eighths on the off-beat half the time, as the 2/4 hornpipes above. The level's
gate came from the real singing (vocadito), which the rule first made worse: a sung note that ends
before the next leaves a rest, not a held note, and the detector misses soft sung onsets, so the
rule silenced frames that lay across notes (its moves within 50 ms of an annotated onset 0.50 to
0.41 of them, A1; 0.52 to 0.43, A2). With the gate, 0.45 and 0.48 (146.7 / 488.4 ms, A1; chance 173
/ 470); 12 dB lost both renders the rule had gained, 30 dB kept them and gave the singing 0.43. The
renders are as with the rule ungated: 138 of 157, 140 of 153.

**A compound meter's beat, from the long notes** (:meth:`LiveDance._meter`): the network hears a
jig's 6/8 as two eighths to the beat (174 bpm at a dotted quarter of 116), a level its bars do not
have, as surely as it hears a reel's beat (Battle the Cash: 0.87 and 0.73 at the second and fourth
eighths of its bars, 0.37 at their downbeats), and the tracker follows it. Yet a jig's long notes,
the quarters of its quarter-eighth pairs, come a dotted quarter apart or two: the accents whose
period induces the metre's clock (Povel and Essens, above; Longuet-Higgins and Lee, "The rhythmic
interpretation of monophonic music", Music Perception 1(4), 1984: a long note starts a metrical unit
at least as long as itself). So where most onsets have a pitch (``METER_VOICED``, 12 of the last
16), at each long note the last ``METER_NOTES`` (4) are set against the tracker's predicted beats:
where fewer than ``METER_ON_BEATS`` (0.85) of them lie on one (within 50 ms), every gap between them
is a whole number of one pulse's beats (to 45 ms) and that pulse is 3 : 2 or 2 : 3 to the tracker's
beat (to 6 %), 0.9 of the posterior (``METER_SHARE``) is moved to the pulse's tempo with a beat at
the note (:meth:`OnlineBeats.reseed`: the tempo transitions never reach a 50 % step), and for
``METER_HOLD_S`` (7 s) the network is not heard (each frame weighs every state alike, as in a held
note): the long notes' accents carry the beat, not the network, which hears two eighths, until the
tracker has held the pulse's tempo (``TEMPO_HOLD_AFTER_S``), whose damping then keeps the network's
two eighths away while it sets the phase again. Other ratios are left alone: a pulse twice or half
the beat is a level of the same metre, where the phase is in doubt, not the level (the 2/4 tunes
above). **Equal notes at the threshold are alike**: a note as long as the one before it, to within a
frame (``LONG_SAME_FRAMES``), where its threshold is within a frame of it too, is long only if that
one was: at music21's tempo, a dotted quarter of 80, a jig's eighths are 0.25 s, 12 and 13 frames
apart in turn as each onset falls to a frame, and every 13-frame one was a long note, an accent
every other eighth that the music does not have. Chosen on the ten jigs of ``REELS_JIGS`` at a
dance's tempo, a dotted quarter of 116 (``benchmarks/live_timing.py``'s ``JIGS_AT_DANCE_TEMPO``,
added for it): 4 of 10 meet 30 / 60 ms instead of 2 (Battle the Cash 56.2 / 92.7 to 11.2 / 28.5 ms,
Billy O'Rourke's 57.2 / 95.5 to 11.6 / 40.6), 5 of 8 tempo changes followed within 4 beats instead
of 2. On the 157 renders: 139 meet 30 / 60 ms instead of 138 (Push About the Jorum, 10 % faster,
17.3 / 75.6 to 11.3 / 48.3 ms, by the equal notes' rule), 140 of 153 tempo changes followed within 4
beats as before; Der Lindenbaum 5.8 / 18.5 to 12.3 / 23.3 ms (it meets either way), the Avalanche
Clog's change followed after 4 beats, not 3, and every other clip within 0.3 ms (mean) and 1 ms
(p95) of before. The twenty reels and jigs at music21's tempo: 3 of 20 as before; five of its jigs
land 10-24 ms closer (mean), none met. Tried and rejected: six long notes, not four (3 of the ten
jigs); with six, the network still heard while the pulse is told (3 of 10 too, but at music21's
tempo Battle the Cash stayed on two eighths, 78.8 / 125.7 ms); onsets observed in the network's
place (3 of 10, not 4); the gate of one line (8 of 16 with a pitch: Haydn op. 1/1, 11 of 16 where
the rule took it to 103 bpm at 103 s, 20.3 / 58.3 to 37.0 / 195.6 ms) or of 14 (Billy O'Rourke's
lost); a note shorter than 0.6 of the one before never a long note, which the jigs at 80 need (their
eighths after a quarter are long notes still; with it Battle the Cash met there, 14.4 / 40.7 ms),
but which cost eleven dotted hornpipes their tempo changes' prompt following (at once to after 3-4
beats) and Push About the Jorum, slower, its 30 / 60 ms (18.8 / 50.8 to 18.8 / 70.2); a longer
threshold, ``LONG_NOTE_S`` 0.26 or 0.27 s, which gave the reels and jigs at music21's tempo 5 of 20,
not 3 (Billy O'Rourke's 74.2 / 151.4 to 15.3 / 33.6 ms), but cost Der Lindenbaum its 30 / 60 ms
(12.3 / 23.3 to 23.1 / 239.5; 0.26 Haydn op. 1/1's too) and the same eleven hornpipes their prompt
following. The hold was first 3 s, renewed at each long note on a predicted beat while the tracker
kept the pulse's tempo. Judged on the next ten jigs of the corpus at 116 (``NEXT_JIGS``), that met 0
of 10 (1 without the rule): the renewals kept the network unheard for the rest of the tune, and the
tracker, steered by the long notes alone, drifted and followed the tempo change late (Blooming
Meadows 12.6 / 41.3 ms without the rule, 18.0 / 71.8 with it). Held 7 s once: 2 of 10 meet, 5 of 10
changes followed, and the first ten 4 of 10 as before, closer (Battle the Cash 5.7 / 13.0 ms, Billy
O'Rourke's 7.7 / 24.5); 4 s: 2 and 4, and 3 of the first ten; 6 s: 2 and 5, and 3; 8 s as 7; 10 s: 1
of the ten. The 157 renders and the reels and jigs at music21's tempo as with 3 s renewed. On the
ten after those (``LATER_JIGS``), run once, unseen: 3 of 10 meet, 1 without the rule (Bully for You
40.6 / 86.0 to 14.6 / 48.9 ms, Butcher's March 56.5 / 95.5 to 7.5 / 23.3), 3 as with the hold
renewed (Butcher's March 14.8 / 44.3, its change followed after 8 beats, not 3), 3 of 9 changes
followed within 4 beats, 2 with the hold renewed, 1 without the rule. **Most of the posterior
moves**: with half of it moved (``METER_SHARE`` first 0.5), spread over the pulse's tempi and the
frames about the note, the old tempo's half, concentrated, still gave the likeliest time to the next
beat, and the robot danced two eighths until the rule fired again (Broken Lantern: 3 s later, 37.2 /
174.8 ms). With 0.9 (0.75 alike; the two tried) the first move holds: of the thirty jigs at 116, 10
meet instead of 9 (Broken Lantern 15.1 / 55.3 ms), Brisk Young Lads 9.5 / 37.7 to 6.3 / 22.2,
Blooming Meadows 13.0 / 31.1 to 9.3 / 28.2, three changes followed sooner (Butcher's March at once,
not after 3 beats, its p95 23.3 to 38.7 ms); chosen on all thirty, the last ten seen by it too. The
157 renders are as before, clip for clip; the reels and jigs at music21's tempo 3 of 20 as before,
four of its jigs 1-15 ms closer. Tried and rejected with it: the pulse found as a divisor of the
long notes' gaps where no gap is one pulse (Barney Brallagan's come three dotted quarters apart): as
3 : 2 of the tracker's beat, four jigs were danced between the two levels (Bobbing for Eels 56.5 /
92.0 to 64.4 / 161.4 ms) for one closer (the Bridal Jig 56.0 / 97.6 to 17.5 / 74.3), none met more;
as any divisor of the smallest gap, reels were taken for jigs too (the Alhambra Reel 162.8 / 249.5
to 203.9 / 249.5). Still failing: jigs in running eighths, or whose long notes come once a bar, on
the tracker's two-eighth beats as well as on the dotted quarters (Belle of the Kitchen's "three
eighths, a quarter, an eighth"; 13 of the 30 jigs at 116), where only the eighths' grouping in
threes tells the metre; the network's downbeat output marks every other eighth there too. **A note
much shorter than the one before is no long note for the metre** (:meth:`LiveDance._meter_after`):
the rule's long notes are the accent's, but each only once it has sounded ``METER_AFTER_SHARE``
(0.6) of the interval before it, with no other onset (a quarter after an eighth at once, an eighth
after a quarter never). At music21's tempo, a dotted quarter of 80, a jig's eighths (0.25 s) are
long notes by ``LONG_NOTE_S``, so the rule's last four came an eighth apart, no pulse of the jig's,
and it never fired. Povel and Essens's accent falls on the second of a two-tone cluster, not on a
short note after a long one; as a rule for every long note this cost eleven hornpipes their prompt
following (above), for the metre's alone nothing: the 157 renders and the thirty jigs at 116 are as
before, clip for clip. The ten jigs at 80 (``REELS_JIGS``), on which it was built: 2 of 10 meet 30 /
60 ms instead of none (Barney Brallagan's 55.7 / 125.6 to 8.3 / 17.2 ms, Barney's Goat 56.9 / 125.6
to 9.0 / 25.9), 7 of 10 are danced at the dotted quarter instead of 2 (Battle the Cash 54.7 / 125.9
to 31.4 / 249.3 ms on 0.93 of its beats: for a beat or two after each hold ends it goes back to two
eighths), 3 of 9 changes followed within 4 beats instead of none; 0.75 alike, 0.5 two fewer (the
eighths of 0.25 s, 0.5 of the quarter before, counted again). **Once the rule has fired, far tempi
are damped harder** (``METER_DAMP``: 0.8 of their posterior kept a frame while the beat is held, not
``TEMPO_DAMP``'s 0.95), until a silence sends the robot home (the next song starts free): when the
hold ended and the network was heard again, its two eighths, 1.5 times the pulse's tempo and so far
from it, still took the beat for a beat or two (Battle the Cash at 80, 31.4 / 249.3 ms). Of the ten
jigs at 80: 3 meet 30 / 60 ms instead of 2 (Battle the Cash 15.7 / 19.6 ms), 5 of 9 changes followed
within 4 beats instead of 3, the Belle of the Kitchen 81.5 / 250.9 to 20.1 / 65.4 ms; 0.5 alike. The
157 renders and the thirty jigs at 116 as before, clip for clip. Still left: once the hold has
ended, the network's two-eighth peaks fall on each of a dotted quarter's three eighth phases once a
bar, so they add noise to the phase and nothing to it (Belle of the Kitchen and Billy the Barber at
80 move an eighth off for a beat after the hold: 20.1 / 65.4 and 18.5 / 78.2 ms); the network's
observation drawn towards the flat one after the hold (0.3 or 0.6 of its contrast kept) met no more
clips, and at 0.3 lost Broken Lantern (14.2 / 60.4 ms). Tried and rejected for the jigs in running
eighths: long notes every three two-eighth beats (an odd number of them at least once: a bar of
three, not two bars of duple time) over onsets half a beat apart, taken as a bar of two dotted
quarters; 2 of the 30 jigs at 116 met (Belle of the Kitchen 57.2 / 92.7 to 10.2 / 23.7 ms, Bottle of
Brandy 55.9 / 89.2 to 14.7 / 45.0), none of ten more (``--set new-jigs``) changed, and it cost 3 of
ten tunes in three-four (``--set triple``: O'Neill's airs at 150 quarters, running eighths with a
long note a bar; 7 meet, 4 with it), which look the same to it. On one of them the compound meter's
rule as it stands fires rightly (The Brown Thorn: at 5.4 s, the tracker from 101.5 to the quarter's
150), but its hold keeps the network unheard through the tempo change at 9.8 s, heard only at 12 s
in the onsets' intervals (46.7 / 168.7 ms). Also rejected: that rule's pulse checked as the mean of
the gaps, not the shortest gap, against each of them; it took strathspeys' dotted gaps (0.36, 0.64
s) for a compound pulse: with the rule above, 12 strathspeys no longer met (the one traced, A Willie
We Have Miss'd You, by this). Ending the compound rule's hold once the onsets' intervals hear a
new tempo does not help The Brown Thorn (tried on it alone): they hear it at 12.0 s, 0.4 s before
the hold ends (41.2 / 156.3 ms).

**Hysteresis on the beat, rejected.** Haydn op. 1/1 follows its tempo change after 10 beats
because the predicted beat recedes: the next beat is predicted right (88.68 s), then later and
later as no peak comes, until the beat passes unserved. Keeping the beat predicted at the last
frame while it is due within 1 s and its pooled posterior is at least 0.8 of the argmax's made
Haydn 18.4 / 54.7 ms (from 20.3 / 58.3), but a spurious peak 0.4 s before the next beat (89.18 s)
still carried the beat past it, so the change was followed no sooner; over all 227 renders it
gained one (Belle of the Kitchen at 80, 20.1 / 65.4 to 11.1 / 28.2 ms) and lost one (Miss
Stuart's Strathspey 11.2 / 40.0 to 15.7 / 63.9), the three-four and new jigs unchanged.

**Long notes four beats apart are regular too** (``ACCENT_BEATS``): a phrase's long notes often
come a bar of 4/4 or two bars of 2/4 apart with only short notes between (a reel's eighth at the
end of every other bar of sixteenths, a strathspey's cadences), and a beat or two never paired
them. Chosen on all 227 renders before it (one, two or four beats: 167 of 227 meet 30 / 60 ms
instead of 164, none fewer: Miss Stuart's Strathspey slower 38.9 / 151.3 to 11.4 / 36.0 ms, the
Belle of the Kitchen Jig at 80 20.1 / 65.4 to 10.5 / 18.0, the Black Sheep Jig at 116 115.2 /
227.6 to 12.1 / 52.8; the tempo changes followed as before, 168 of 213; the bundled Beethoven 5,
failing either way, 37.9 / 101.1 to 47.3 / 115.6). Three beats as well cost Barney Brallagan's Jig
at 80 (9.4 / 17.2 to 75.0 / 250.8: a jig heard at two eighths has a bar every three), 166. Judged
on twenty of O'Neill's 1850 dances nothing had seen (``--set oneills-dances``, ten reels and ten
hornpipes): 11 of 20 meet either way, one failing hornpipe worse (152.3 to 167.7 ms).

**A confident phase is not overturned by long notes** (measured; left as it is). In a reel of even
eighths at music21's tempo (the All the Way to Galway Reel) the network peaks on the off-beat
eighths (in the first bars, 0.25 s apart at ``LONG_NOTE_S``, they are accented as long notes too),
and within a few beats the states at the quarter notes' phase hold under 1e-3 of the posterior: the
quarter notes on the beat, a run of regular long notes (``ACCENT_GAIN_STREAK``), leave them under
1e-3, and the robot dances the off-beat. Tried: before a regular accent weighs its states, those at
the tempo heard (to ``PULSE_TEMPO_TOL``) that had a beat at the note given 0.4 of their tempo's mass
between them (a phase reset at a regular long note). Of all 250 clips 165 met 30 / 60 ms instead of
179, 172 changes were followed instead of 182: the off-beat reels land closer (Galway 123.5 / 249.6
to 40.6 / 249.5 ms, the Red Cross Hornpipe 227.4 to 119.4 mean) and two met (the Albemarle Hornpipe
38.4 / 249.6 to 10.6 / 38.1), but strathspeys, jigs at 80 and O'Neill's hornpipes, whose regular
long notes fall off the beat at times, were pulled off it (Barney's Goat 8.5 / 25.8 to 53.4 / 270.6;
O'Neill 1625-1700 #4 7.4 / 12.2 to 114.6 / 240.4), and Haydn op. 1/1 lost its beat (20.0 / 57.2 to
48.3 / 209.8). Given to every tempo, not the one heard, the reset moved the tracker to another tempo
on a dotted rhythm. Also tried: long notes eight beats apart regular too (178 meet, a jig at 116
lost, none gained); a melody's long notes judged against the note before from its first onsets, not
from the sixteenth onset on (178 meet and 181 followed: Der Lindenbaum and the Belle of the Kitchen
at 80 lost, one jig gained). The melodic cues of the beat, measured on 99 of the corpus's 2/4 reels
and hornpipes in sixteenths (the leap into a note, a turn of the contour, a high or low note, a
repeat), tell the beat's sixteenth from the off-beat eighth in at most 68 % of the tunes: not
pursued.

**A tempo given** (:attr:`LiveDance.tempo`, ``listen --tempo``): where the music's beat is known
roughly (a band's count-in, a set list), the tracker is kept at that level. Every frame, the tempi
further than ``TEMPO_GIVEN_BAND`` (1.3) from it keep ``TEMPO_GIVEN_DAMP`` (0.9) of their posterior,
so within a second none is left, while a change of 10 % is still followed; the compound meter's
rule takes no pulse outside the band. A jig's running eighths give the rules above nothing to find
its dotted quarter by, and its tempo given does: with each render's first tempo given as a listener
taps it (``benchmarks/live_timing.py --tempo-given``: the score's beat by octaves into 80-160 bpm),
23 of the 40 jigs at 116 meet 30 / 60 ms instead of 13 (the Bridal Jig 56.0 / 97.6 to 7.1 / 33.9
ms), and of all 247 renders 187 instead of 178, 191 of 233 changes followed instead of 180. It costs
where the tempo given is a level the music marks less well than the one the tracker finds (Haydn
op. 1/1's beat of 60 given as 120: 20.3 / 58.3 to 40.5 / 101.7 ms; Clara Schumann's op. 17/3), and
a slow beat leaves which of its halves is the beat to the tracker: a 2/2 hornpipe's half note
given, 60, it took the other quarter on most of them (the Admiral's Hornpipe 3.5 / 7.9 to 328.3 /
489.6 ms), so the tempo to give is the beat to dance.

**A beat tapped** (:meth:`LiveDance.tap`; ``listen --tap``, a desk's OSC ``/melomotion/tap``,
the studio's Tap button): an operator taps along with the music, as on a lighting desk's
tap-tempo key, and so gives the tempo and the phase without knowing the tempo's number. From the
second tap of a series (taps less than ``TAP_SERIES_GAP_S`` apart), its last ``TAP_RECALL`` taps
are numbered by beats (a double tap's second dropped, a missed beat skipped) and the
least-squares line through them gives the beat interval and the last beat's time: each tap's
error is averaged out, where the median interval keeps it (four taps each off by a normal
20 ms, at 134 bpm: the median interval is 3.4 % off (RMS), the line's slope 2.0 %). That
tempo is the tempo given (as above, until the next series, or a silence: the next song starts
free; but taps in the silence itself, a count-in, are kept for the next song), and
``TAP_SHARE`` (0.9) of the posterior is moved to it with a beat at the line's last beat
(:meth:`TwoTempoBeats.reseed`); a compound meter's hold (below) is released, the network heard
again. Measured with ``benchmarks/live_timing.py --tapped``: an operator taps each render's
second to fifth beats at the level a listener taps (as with ``--tempo-given``), each tap off by a
normal error of 20 ms (seeded): of all 247 renders 194 meet 30 / 60 ms, against 187 with the
tempo given and 178 with nothing, and 198 of 233 changes are followed within 4 beats (191,
180); of the 40 jigs at 116, 28 meet (23, 13). The jigs whose tempo given left them an eighth
off are danced on their beat (Captain Holmes' Jig at 116: 160.7 / 181.9 ms with the tempo
given, 6.7 / 27.7 tapped). Against nothing given, two lose: Haydn op. 1/1 as with the tempo
given (20.3 / 58.3 to 40.3 / 101.3 ms) and Der Lindenbaum (7.9 / 19.6 to 16.4 / 60.2); with
the median interval (first tried) Clara Schumann's op. 17/3 was lost too (193 met). The taps
do not hold a phase the music argues against: on the 2/4 reels danced on the off-beat (the 7th
Regiment Reel, 191.1 / 249.8 ms either way) the tapped phase holds for a beat or two and the
running sixteenths pull it back to the off-beat; tap again to correct.
**A count-in**, four beats tapped in a silence before the music (``benchmarks/live_timing.py
--counted-in``: at each render's first tempo, 20 ms off, the render after them, scored from its
first note, no warm-up): 189 of the 247 renders meet 30 / 60 ms against 143 unhelped on the same
terms (``--no-warm-up``), 197 of 233 changes followed against 180, the median landing 5.2 ms
against 9.4; 50 gained, 4 lost (Haydn op. 1/1, 20.2 / 58.0 to 39.3 / 104.7; the Chorus Jig at
116, danced two eighths, 7.2 / 19.4 to 210.9 / 257.3; two of O'Neill's reels just over 60 ms
p95). Of the 19 renders danced off their beat unhelped (p95 over 200 ms, under half of the
beats hit: 16 2/4 reels, hornpipes and dances, a string quartet, two jigs at 116), 5 reels and
hornpipes are danced on it (the All Aboard Reel 145.3 / 249.6 to 5.1 / 15.3 ms), which four
taps in the music never did: the phase set before the running sixteenths are heard holds (why
it holds there and not after four taps is not known: moving 0.99 of the posterior at each of
the four, not 0.9, changed none of the 16 reels and hornpipes, nor the quartet). Told the
count (:attr:`LiveDance.count_in`, ``listen --count-in 4``), the robot makes its move on the
beat after the count's last tap (:meth:`LiveDance._downbeat`): it leaves by its lead before any
music is heard, so that it lands as the music comes in, where the taps' line puts that beat, by
at least ``COUNT_IN_SHARE`` of the amplitude (how loud the music comes in is not yet known); a
beat later with still no music it goes home again, and a move that can no longer land on that
beat (the last tap reached the listener too late) is not made, and said. The benchmark's
``--counted-in`` (told the count) against ``--counted-in-taps`` (the same taps, not told):
the music's first beat is landed on (within a quarter of a beat) in 238 of the 247 renders
against 61 (those whose music comes in before it, a pickup heard), within 30 ms in 181
against 37 (median 18.1 ms: the four taps' error, extrapolated a beat); 189 renders meet 30 /
60 ms either way and 197 of 233 changes are followed. Not told the count, the robot rests
until the music is heard, and moves from the next beat it can land on.

**Tapping along** (:meth:`LiveDance._tapping`): while the taps keep coming (the last that set
the tempo less than ``TAP_SERIES_GAP_S`` ago) the beat is not lost, quiet or unclear, and a
tap finds a beat that was: the operator conducts, and the robot dances where the sound does not
mark the beat. **From a series' fifth tap on** (after ``TAP_MOVES``, 3, that set the tempo), a
tap no longer moves the posterior: it weighs each state by ``1 + (TAP_GAIN - 1) exp(-d**2 / 2
sigma**2)``, ``d`` the time from the tap to the state's nearest beat then, ``sigma`` =
``TAP_SIGMA_S`` (40 ms, twice a tap's error), ``TAP_GAIN`` 20 (:meth:`OnlineBeats.tapped`): the
taps and the music are two noisy witnesses of one beat, and the tracker weighs both. People
tapping along correct each tap by the last one's asynchrony, in phase and, more slowly, in period
(Mates, "A model of synchronization of motor acts to a stimulus sequence", Biol. Cybern. 70,
1994; Repp, "Processes underlying adaptation to tempo changes in sensorimotor synchronization",
Hum. Mov. Sci. 20(3), 2001), so after a tempo change their taps come late for some beats;
where the music marks the beat it now leads there, and the taps still decide what it cannot
(which of two phases, a beat where the sound gives none). Measured with ``benchmarks/
live_timing.py --tapped-along``, whose operator keeps time so (phase correction 0.5, period
0.2, 20 ms SD at a steady tempo; about 6 beats late after a 10 % change, up to 80 ms): of all
247 renders 208 meet 30 / 60 ms (178 with nothing), 206 of 233 changes are followed within
4 beats (180), 31 of the 40 jigs at 116, the median landing 5.9 ms; against nothing, 33 gained
and 3 lost (Haydn op. 1/1 20.3 / 58.3 to 23.0 / 69.4 ms; the Arbana Reel 5.0 / 8.7 to 14.9 /
114.6; O'Neill's 3/4 tune no. 37 11.2 / 37.4 to 13.4 / 61.0). With every tap moving the
posterior, as until December 2026, the same operator had 154 renders meet and 95 changes
followed (median 19.8 ms): the robot danced the operator's lag (Le Petre's Hornpipe 22.6 / 72.8
ms; weighed, 6.5 / 32.9). With an operator who followed a change at once (the benchmark's
first), moving met 207. Mozart's K. 80, on which the robot sways unhelped (the beat lost for
89 % of it), is danced at 21.5 / 58.4 ms; the other strings land within the taps' own error
but not within 60 ms p95 (Beethoven's op. 18/1 27.6 / 71.5, Haydn's op. 74/1 25.2 / 71.7), nor
does the bundled Beethoven 5, whose fermatas the benchmark's operator taps through (68.9 /
147.9). Chosen on eight clips (gains 5, 20, 100; at 5 the 2/4 reels went back to the off-beat
and K. 80 to 25.6 / 69.3, 100 as 20) and on eleven for the width (25 ms: Haydn op. 1/1 met but
Lady Mary Ramsay's and no. 37 lost 20-40 ms p95; 60 ms: K. 80 27.9 / 69.6), then judged on all
247. Tried and rejected: moving the posterior where the beat would be unclear (salience under
``UNCLEAR_BELOW``) and weighing elsewhere (the strings within 3 ms either way, Beethoven 5
80.7 / 146.7); moving it only where it disagrees with the taps (with the first operator: 204
met, the strings and off-beat reels drifting between corrections). And four taps alone do not
vouch for a beat the music does not mark: with the beat never lost in a song once tapped, the
strings were danced far off their beats (K. 80 89.0 / 205.3 ms, half the beats hit) and Clara
Schumann's op. 17/3, lost for 7 % of it before, no longer met (13.6 / 28.9 to 44.7 / 256.1 ms).

**Moves that land on the beat** (:class:`LiveDance`): the expressive preset's rule of the beat, on
what has been heard: on every predicted beat the joints the robot marks for dance swing, the
``both`` joints to one side and then the other, the others out and back, by a displacement that
grows with the loudness of the last beat against the loudest heard (``AMPLITUDE_DEG`` at the
loudest), the up-and-down joints reaching out less on a low note than on a high one (the melody's
height; as far as the loudness says while no pitch is heard). The move for a beat leaves at ``beat -
lead`` where ``lead`` is the servos' travel as the plan times a move on this controller
(:func:`melomotion.motion.commanded.move_travel`: each joint's trapezoid within its speed and
acceleration limits) plus the wire's transmit time and the robot's latency, so it lands on the beat
by the servo model (until December 2026 the travel was each joint at its speed limit with no
acceleration, and by the servo model every move landed some 125 ms late: a 10 degree move of an
AL5A's base takes 163 ms, not 54). The beat itself is still judged (its clarity, the activation on
it) at the moment a move at the speed limits would leave for it, as the tuning below was made on
(:meth:`LiveDance._judge`). A move is decided at the last frame heard before it must leave, where a
sound card's block of frames comes at once, at the block's last frame if it must leave before the
next block (:meth:`LiveDance.feed`; until December 2026 only within a frame, and in 100 ms blocks
every beat whose move had to leave in the 80 ms after a block was passed over); a prediction that
moves later is absorbed by the next beat (moves are never re-sent); a beat predicted less than
``SERVED`` (0.7) of a beat after the last one moved on is taken for that beat, its phase moved, not
the next (decided a trapezoid's lead ahead, the tracker's phase flips by half a beat made two moves
a quarter of a beat apart: Lindenbaum 17.7 / 132.2 ms, now 12.2 / 21.0). A move leaves no earlier
than the wire is free and the last move has landed: where the lead is longer than a beat (a slow
wire, a wide move at a fast tempo), the move goes to the first predicted beat it can still land on
(``passed`` in the log counts the beats passed over), never late. The way home in a silence and a
sway wait for the move on its way to land (before, both cut it short). A move whose lead grew past
its beat at the last frame (a louder beat or a higher note heard just before it was due) is
shortened instead, towards where the servos are, if at least ``SHORTEN_MIN`` (0.6) of its way still
fits (:meth:`LiveDance._shortened`). A beat whose move would be decided once the music has ended
(the last ``HUSH_FRAMES``, 60 ms, below ``SILENCE_DB`` and no onset for ``HUSH_BEATS``, two beats: a
last chord held and died away) gets none: the robot holds its pose, as a dancer does when the song
is over, where it made two to four more moves into the silence after a chorale's, a song's or the
rag's last chord (logged as a beat ``hushed``). A band's stop on a beat is not taken for an end: its
silence comes within two beats of an onset, and a move decided in it is the one for the beat the
band comes back on (a general pause of 0.8 s in the rag: with silence alone, that move was lost).
Silence (the last ``REST_S`` below ``SILENCE_DB``) sends the robot home slowly, where it rests still
or, with :attr:`LiveDance.idle` ``"breathing"`` (``listen --idle breathing``), breathes as the
offline modes' idle breathing does until the music is heard again (:meth:`LiveDance._breathe`: the
head and base joints, five commands a second, each to where the breath will be at the next, at the
speed that gets it there). At rest the tracker observes every state alike at a silent frame (below
``SILENCE_DB``), since a silence says nothing of the beat (observing the network's near-zero
activation there, as until December 2026, left after 4 s all but 1e-7 of the posterior on tempi
under 80 bpm, which have the fewest beats to miss, and the next song was danced at half its tempo or
lost for seconds), and on going to rest its posterior starts again as at the start, the next song
free, unless a count-in has begun (:meth:`TwoTempoBeats.restart`). A beat whose activation stays low
for ``LOST_BEATS`` predicted beats is "lost", said in the log, and no move on a beat is sent until
the activation comes back, to twice that in a frame heard since (until December 2026 the frames just
before the loss counted, and found it again at once); the robot sways meanwhile, as below.

**A beat that is not clear** is lost too (:meth:`LiveDance._clarity`). The tracker always predicts a
beat, even where the music gives none to hear: a string ensemble's slow, legato attacks give the
network and any onset detector little more at the beats than between them
(``benchmarks/live_timing.py``, librosa's SuperFlux, Boeck and Widmer 2013, at the score's beats
over its mean: 1.5-1.7 on three of the four string renders that no tracker follows, offline
included, 2.6 on the fourth, and 2.6-13 on the other renders). So at each predicted beat the
*salience* of the last ``CLEAR_BEATS`` predicted beats is measured on what has been heard: the
network's activation at them (its largest within a frame) over its mean since the first of them.
Under ``UNCLEAR_BELOW`` the beat is lost, said with its salience, and the robot sways slowly with
the loudness (every ``SWAY_S``, no landing claimed) instead of dancing on guesses; over
``CLEAR_ABOVE`` it is found again, if the onsets mark those beats too: the spectral flux at
them (its largest within a frame) over its mean since the first, at least ``ONSETS_CLEAR``
(1.35). The network's activation peaks on a steady hiss as well, at random (a mean of
0.25-0.35 on white noise at -26 dBFS), and the tracker, following those peaks, called the beat
clear after 17-40 s on three of four such half-minutes and danced; the flux has no more at the
beats than anywhere on a hiss (1.11-1.22 where the beat was found; 1.5-8 on the renders the
robot dances, 1.23-1.36 on the bundled Beethoven 5, which is never lost). With it and the quiet
beat's fix (above), the 247 renders land as before, but for three by 0.1 ms.
**Applause** has onsets near any beat predicted, so the network and the onsets both mark the
tracker's beats (salience 1.4-2.8, the onsets' 1.4-3.5), and the robot danced 55-150 moves a minute
to a crowd's clapping. What it lacks is a pulse: each clap comes when it comes. So at each
predicted beat the spectral flux's autocorrelation over the last ``PULSE_WINDOW_S`` (6 s) is taken
at the tracked beat's interval and at twice it (:meth:`LiveDance._periodicity`), and its mean over
the last ``PULSE_BEATS`` (6) beats is the *pulse*: 0.5-0.8 (per-render medians) on the renders the
robot dances, 0.03-0.12 on a crowd's applause and on noise. Under ``PULSE_LOST`` (0.12) the beat is
lost as unclear ("no steady pulse"), and a beat lost as unclear is found again only where the pulse
was at least ``PULSE_FOUND`` (0.2) at each of those beats. On the 247 renders 178 meet 30 / 60 ms
and 180 of 233 changes are followed, as before; only three string renders that meet neither way
moved (Mozart's K. 80 from 54.5 / 119.3 to 80.6 / 160.0 ms, its beat lost for longer). But a 6 s
window still holds the song's pulse for seconds after it ends: after a song that ended in applause
the robot danced on 5-20 s into it (median 8.5 s; after Haydn's op. 1/1, seven crowds of twelve
were danced to to the end). **The song's end** is heard as the end of pitched sound: each frame's
share of its power (100 Hz-6 kHz) in spectral peaks that are peaks in the two frames before it too
(:meth:`BeatStream._tonality`: partials last, the peaks of noise and of a drum's hit move from
frame to frame) has a second's median of 0.2-0.65 on seven renders measured (strings, piano, fiddle
tunes, a song), 0.02-0.06 on applause and 0.01-0.04 on drums alone. Where that median has been
under ``TONAL_BELOW`` (0.12) for every second of the last ``PULSE_SHORT_S`` (3 s), the pulse is
taken over those 3 s too, its mean over ``PULSE_SHORT_BEATS`` (2) beats; under ``PULSE_SHORT_LOST``
(0.3) the beat is lost, and a beat lost as unclear is not found again there unless it reaches that.
A shorter window is noisier: on applause it gives 0.09-0.3 (hence 0.3, not 0.12), on drums alone
0.55-1.0, so a drum solo is still danced to (a test). After 35 s of five pieces (the rag,
Lindenbaum, Haydn's op. 1/1, the Bridal Jig, K. 80) and 20 s of fifteen or forty people clapping
(six seeds each) the robot's last move on a beat comes 3.8-7.7 s into the applause (median 4.0 s,
90 % by 4.9 s; it was 8.5 s and 17.6 s). Limits: a few people clapping, each steadily at a rate of
their own, can be danced to for a beat (eight people, one seed of six: one move after 12 s, where
it was 56); one crowd of fifteen (the tests' seed 1 of six) has its beat found again after 23 s for
one move (17 before). On the benchmark's renders the robot has the beat lost for 83-100 % of the
four string clips and for 0-5 % of the others; the thresholds were chosen on the first seven clips
(one string clip among them), the other three string clips are held out. A predicted beat on a
regular long note (above) counts as heard, at the activation's largest since the first of those
beats, whatever the network's activation there: where the network peaks on a dotted rhythm's short
notes (0.9, against 0.15 at the long notes), the robot danced the long notes right and yet swayed
for 11 s of the Locker's Hornpipe, the beat "not clear" (0.79 of its beats hit; with the rule
0.97).
"""

from __future__ import annotations

import heapq
import math
from bisect import bisect_left
from collections import deque
from dataclasses import dataclass, field

from ..music import beat_model as bm

AMPLITUDE_DEG = 22.0
MIN_AMPLITUDE = 0.35  # share of AMPLITUDE_DEG at the quietest beat that still moves
SILENCE_DB = -50.0
REST_S = 1.5
HUSH_FRAMES = 3  # the last frames (60 ms) below SILENCE_DB ...
HUSH_BEATS = 2.0  # ... and no onset for this many beats: no move is decided (LiveDance._hushed)
LOST_BEATS = 4
LOST_ACT = 0.08
UPSAMPLE = 2  # tracker frames per network frame: tempo steps of 1/100 s, not 1/50
AHEAD_SMOOTH = 2  # tracker frames (20 ms) either side pooled in the time to the next beat
LATENCY_S = (bm.FRAME // 2) / bm.SR  # 32 ms: a frame is ready when its last sample arrived
ONSET_DELTA = 0.1  # an onset's flux over its last 0.4 s mean, share of the last 2 s's largest
ONSET_AVG = 20  # frames (0.4 s) of the moving mean
ONSET_MAX = 2  # frames before that it must not be below
ONSET_COMBINE = 2  # frames (40 ms): onsets closer than this are one
PITCH_FMIN, PITCH_FMAX, PITCH_THRESHOLD = 80.0, 1000.0, 0.15
PITCH_RANGE_S = 8.0  # the melody's recent range, for its height
PITCH_FRAMES = 5  # frames (100 ms) after an onset in which its pitch is looked for
PITCH_VOICED = 3  # voiced frames whose median is the pitch
RING_S = 1.0  # the last pitch heard, at most this long before an onset, is cancelled from its
RING_OWN = 8  # frames, where this many of the last VOICED_RECENT had a pitch in the frames alone
PITCH_KEEP = 50  # the last frames (1 s) whose samples are kept for that (module docstring)
RING_LEFT_DB = -20.0  # a frame left with less than this of its power held only that note
CLEAR_BEATS = 12  # the latest predicted beats whose salience says whether a beat is heard
UNCLEAR_BELOW = 1.5  # salience under which the beat is lost ("not clear")
CLEAR_ABOVE = 1.8  # and over which it is found again, ...
ONSETS_CLEAR = 1.35  # ... where the onsets mark those beats too: their flux over its mean
PULSE_WINDOW_S = 6.0  # the flux's autocorrelation at the beat, over this long (module docstring)
PULSE_LAGS = 2  # frames either side of the beat's interval (and of twice it) it is taken at
PULSE_BEATS = 6  # the pulse: its mean at the last this many predicted beats
PULSE_LOST = 0.12  # under which the beat is lost: no steady pulse (applause, a crowd's noise) ...
PULSE_FOUND = 0.2  # ... and at least which, at each of those beats, for a beat lost as unclear
# to be found again
SHORTEN_MIN = 0.6  # a move whose lead grew past its beat is shortened if this much still fits
SERVED = 0.7  # a beat predicted within this share of a beat after the last moved on is that one
SWAY_S = 2.0  # while the beat is lost: a slow sway every 2 s, not a move on a guessed beat
SWAY_SHARE = 0.4  # of the loudness's displacement
LEVEL_REF_DB = -29.5  # the analysis hears the input at this level (dBFS, module docstring): ...
LEVEL_S = 8.0  # ... the mean power of the loudest LEVEL_TOP frames with sound of the last 8 s ...
LEVEL_TOP = 40  # ... (0.8 s of them; the renders' is 2-4 dB over their mean power) ...
LEVEL_FRAMES = 25  # ... taken at once over the first this many (0.5 s), ...
LEVEL_RANGE_DB = 30.0  # ... by a gain of at most this either way, ...
LEVEL_SLEW_DB = 0.1  # ... changing by at most this a frame (5 dB a second)
QUIET_INPUT_DB = -40.0  # an input whose loudest frame is under this is said to be quiet
QUIET_AFTER_S = 3  # ... as it is heard (listen, the Listen panel) after this many seconds
LEVEL_SAY_FRAMES = 50  # the input's level is logged every this many frames (1 s)


def quiet_input(seconds: int, loudest_db: float | None) -> bool:
    """Whether an input heard for ``seconds`` (its ``level`` records) whose loudest frame is
    ``loudest_db`` is to be said quiet: ``QUIET_AFTER_S`` of it, none over ``QUIET_INPUT_DB``."""
    return seconds >= QUIET_AFTER_S and loudest_db is not None and loudest_db < QUIET_INPUT_DB


TONAL_HZ = (100.0, 6000.0)  # the band whose lasting spectral peaks say a pitch is heard ...
TONAL_LAST = 3  # ... peaks in this many frames in a row (60 ms)
TONAL_FRAMES = 50  # a second's frames, whose median share of power in them ...
TONAL_BELOW = 0.12  # ... under this: no pitched music (applause, a crowd, drums alone)
PULSE_SHORT_S = 3.0  # there, the pulse is also taken over this long, ...
PULSE_SHORT_BEATS = 2  # ... its mean at this many beats, none in a window with music in it, ...
PULSE_SHORT_LOST = 0.3  # ... under which the beat is lost (noisier than the 6 s one: module doc)
BASS_HZ = 120.0  # the filterbank's bands centred below this are the bass's (module docstring)
BASS_SHARE = 0.4  # of the tracker's observation that is the bass's onsets
OBS_POWER = 0.8  # the observation likelihood is tempered by this power (module docstring)
TEMPO_LAMBDAS = (100.0, 250.0)  # the two trackers' tempo stiffness: the offline one's, stiffer
MODEL_WINDOW_S = 4.0  # each tracker's predictive likelihood summed over the last 4 s
MODEL_TEMPER = 4.0  # and their log-likelihood difference divided by this before the weights
MODEL_SWITCH = 0.001  # per tracker frame: the chance that the music switches model (IMM mixing)
TEMPO_BAND = 1.2  # while the beat is held: tempi further than this ratio from the mean ...
TEMPO_DAMP = 0.95  # ... keep this share of their posterior each frame (module docstring)
TEMPO_HOLD_AFTER_S = 6.0  # of a beat heard before it is held
LONG_NOTE_S = 0.25  # an onset with no other this long after it is a long note, accented
LONG_RATIO = 1.6  # or sooner: this many times the interval before it (a dotted pair's long note)
LONG_MIN_S = 0.12  # but never under this, ...
VOICED_RECENT = 16  # ... and only where of the last this many onsets ...
VOICED_SHARE = 0.5  # ... at least this share had a pitch (one line heard: module docstring)
ACCENT_GAIN = 3.0  # the likelihood ratio for a beat at a long note's onset
ACCENT_GAIN_REGULAR = 20.0  # and at one a beat, two or four after one of the last long notes ...
ACCENT_BEATS = (1, 2, 4)  # (those beats: a phrase's long note two 2/4 bars on; module docstring)
ACCENT_TOL_S = 0.03  # ... to within this (module docstring)
ACCENT_RECALL = 4  # the long notes it is compared with
ACCENT_STREAK = 2  # regular long notes in a row (this one too) that make a run ...
ACCENT_GAIN_STREAK = 80.0  # ... and the likelihood ratio for a beat at a run's long note
ACCENT_WIN_S = 0.03  # within this of the onset
PULSE_TOL_S = 0.045  # two gaps between long notes equal to within this make a pulse of them
PULSE_GAIN = 300.0  # a pulse's tempo (to within PULSE_TEMPO_TOL) with a beat at its last note
PULSE_TEMPO_TOL = 0.04
SHORT_PENALTY = 30.0  # in a run, a beat at the short note just before a long one: this less likely
SHORT_BEFORE = 0.35  # a short note: at most this share of a beat before the long note
IOI_WINDOW_S = 1.5  # the onsets of the last 1.5 s, or of the last IOI_WINDOW_BEATS if longer:
IOI_WINDOW_BEATS = 3.0  # the intervals between every pair of them ...
IOI_TOL_S = 0.025  # ... within this of a beat interval, or of twice it, count for it
IOI_NEAR, IOI_FAR = 0.05, 0.15  # a tempo this far from the tracker's (a share), no further
IOI_STEP_S = 0.005  # the beat intervals tried, this far apart
IOI_MIN_PAIRS = 3  # a tempo is heard where at least this many pairs count for it ...
IOI_RATIO = 2.0  # ... this many times as many (and one more) as for the tracker's interval,
IOI_GAIN = 30.0  # and the last one heard agrees: its states weighed by this, whatever their phase
IOI_PHASE_VOICED = 14  # where this many of the last VOICED_RECENT onsets had a pitch, instead ...
IOI_PHASE_GAIN = 3000.0  # ... by 1 + (this - 1) share**2: share, the pairs' onsets on its beats
HELD_BEATS = 1.0  # one line heard and no onset for over this many beats: the network says nothing
HELD_SOUNDING_DB = 20.0  # ... while the note still sounds: within this of its attack's level
LONG_SAME_FRAMES = 1  # one line: a note as long as the one before, to within this (frames), is
# long only if that one was, where its threshold is within as much of it (frame jitter)
METER_VOICED = 12  # where this many of the last VOICED_RECENT onsets had a pitch, ...
METER_NOTES = 4  # the last long notes (of ACCENT_RECALL kept) whose pulse is set against ...
METER_TOL_S = 0.045  # ... each gap between them a whole number of the pulse's, to within this
METER_ON_BEATS = 0.85  # ... fewer than this share of them on the tracker's beats ...
METER_RATIOS = (1.5, 2.0 / 3.0)  # ... and the pulse 3 : 2 or 2 : 3 to the tracker's beat ...
METER_RATIO_TOL = 0.06  # ... to within this share: a compound meter's beat (module docstring)
METER_BEAT_TOL_S = 0.05  # a long note on a predicted beat: within this of it
METER_SHARE = 0.9  # of the posterior moved to the pulse's tempo, with a beat at the long note
METER_HOLD_S = 7.0  # the network unheard for this long: past TEMPO_HOLD_AFTER_S, the tempo held
METER_AFTER_SHARE = 0.6  # a long note for the metre only once this share of the one before
METER_DAMP = 0.8  # once the rule has fired, far tempi keep this share a frame (TEMPO_DAMP's)
BASS_NORM_S = 4.0  # the bass flux over its largest in the last 4 s
BASS_FLOOR = 0.25  # and never over less than this (log-magnitude flux, the bands summed)
TEMPO_GIVEN_BAND = 1.3  # a tempo given (--tempo): tempi further than this ratio from it ...
TEMPO_GIVEN_DAMP = 0.9  # ... keep this share of their posterior each frame (module docstring)
TAP_SERIES_GAP_S = 2.0  # taps further apart than this start a new series (module docstring)
TAP_RECALL = 8  # the tempo tapped: the median of the intervals of a series' last this many taps
TAP_SHARE = 0.9  # of the posterior moved to the tempo tapped, with a beat at the last tap
TAP_WIN_S = 0.03  # within this of the tap
TAP_MOVES = 3  # a series' first taps that set the tempo (2nd-4th) move the posterior; later ...
TAP_GAIN = 20.0  # ... ones weigh it: the likelihood ratio of a beat at the tap, ...
TAP_SIGMA_S = 0.04  # ... falling off from it as a normal of this SD
COUNT_IN_MAX = TAP_RECALL  # a count-in (LiveDance.count_in) of at most this many beats
COUNT_IN_SHARE = 0.7  # of AMPLITUDE_DEG at least, the move on the downbeat counted in
BREATH_PERIOD_S = 0.2  # at rest, breathing (LiveDance.idle): a command this often, ...
BREATH_AFTER_S = 0.3  # ... from this long after the slow way home has landed
IDLE = ("none", "breathing")  # at rest: still, or breathing (as the offline modes' --idle)
DROP_FILL_MAX_S = 10.0  # samples a sound card dropped are filled with silence, at most this long
CLOCK_BLOCKS = 100  # a sound card's blocks over which its clock is tied to the wall clock
RECALL_FRAMES = 120 * bm.FPS  # each frame's figures are kept for the last 2 minutes (Recent)
RECALL_EVENTS = 1024  # and the last this many onsets, pitches and predicted beats


class Recent:
    """The last ``keep`` items (or up to twice as many) of a sequence that grows as long as the
    listening goes on, indexed as the whole sequence would be: ``len`` counts every item
    appended, an index or a slice counts from the first, and a negative one from the last. A
    frame's loudness, flux and activation are read back at most some seconds (the longest: the
    last 12 predicted beats, 13 s at the slowest tempo), so an installation that listens all
    day holds two minutes of them, not the day (it grew by 0.65 MB a minute). A slice reaching
    before the items kept starts at the first kept; an index before it is an ``IndexError``."""

    __slots__ = ("items", "start", "keep")

    def __init__(self, keep: int):
        self.items: list = []
        self.start = 0  # the index of items[0] in the whole sequence
        self.keep = keep

    def __len__(self) -> int:
        return self.start + len(self.items)

    def __iter__(self):
        return iter(self.items)

    def __eq__(self, other) -> bool:
        """Equal to a list (or a Recent) of the same items, while nothing has been dropped."""
        if isinstance(other, Recent):
            return self.start == other.start == 0 and self.items == other.items
        if isinstance(other, (list, tuple)):
            return self.start == 0 and self.items == list(other)
        return NotImplemented

    __hash__ = None  # mutable

    def clear(self) -> None:
        """Empty, as a new sequence (its length 0)."""
        self.items.clear()
        self.start = 0

    def _trim(self) -> None:
        if len(self.items) >= 2 * self.keep:
            drop = len(self.items) - self.keep
            del self.items[:drop]
            self.start += drop

    def append(self, item) -> None:
        self.items.append(item)
        self._trim()

    def extend(self, items) -> None:
        self.items.extend(items)
        self._trim()

    def _index(self, i: int) -> int:
        j = (i + len(self) if i < 0 else i) - self.start
        if not 0 <= j < len(self.items):
            raise IndexError(f"item {i} of {len(self)} is not kept (the last {self.keep} are)")
        return j

    def __getitem__(self, i):
        if isinstance(i, slice):
            a, b, step = i.indices(len(self))
            if step != 1:
                raise ValueError("a Recent is sliced with step 1 only")
            return self.items[max(0, a - self.start) : max(0, b - self.start)]
        return self.items[self._index(i)]

    def __setitem__(self, i: int, value) -> None:
        self.items[self._index(i)] = value

    def bisect_left(self, x) -> int:
        """:func:`bisect.bisect_left` over the items kept (ascending), as an index of the
        whole sequence."""
        return self.start + bisect_left(self.items, x)


def _silent(rms: float) -> bool:
    """Whether a level (RMS, full scale 1) is silence: under ``SILENCE_DB``."""
    return 20 * math.log10(max(rms, 1e-12)) < SILENCE_DB


def _bisect_left(seq, x) -> int:
    """``bisect_left`` over a :class:`Recent` or a list (as a test gives one)."""
    return seq.bisect_left(x) if isinstance(seq, Recent) else bisect_left(seq, x)


class BeatStream:
    """BeatNet's activations frame by frame as samples arrive (module docstring); ``level``:
    heard at ``LEVEL_REF_DB`` whatever the input's level (``listen --auto-gain``; ``False``, the
    default: as it comes, as the offline network hears a file; its level is measured either
    way)."""

    def __init__(self, level: bool = False):
        import numpy as np

        self.level = level
        bm._weights()  # loaded (and announced if slow) before the first samples come
        self.fb = bm.filterbank()
        self.win = np.hanning(bm.FRAME).astype(np.float32)
        self.buf = np.zeros(bm.FRAME // 2, np.float32)  # the offline front padding
        self.start = 0  # sample index (in the padded stream) of buf[0]
        self.frame = 0  # next frame to compute
        self.prev = None
        self.state = None  # the LSTM's, carried from block to block
        self.rms = Recent(RECALL_FRAMES)
        self.flux = Recent(RECALL_FRAMES)  # spectral flux per frame (the positive difference)
        self.bass = Recent(RECALL_FRAMES)  # the same in the bands centred below BASS_HZ
        freqs = np.fft.rfftfreq(bm.FRAME, 1.0 / bm.SR)[: self.fb.shape[0]]
        centres = (freqs[:, None] * self.fb).sum(0) / self.fb.sum(0)
        self.nbass = max(1, int(np.sum(centres < BASS_HZ)))
        self.pitch = Recent(RECALL_FRAMES)  # f0 per frame (Hz; 0: no clear pitch)
        self._frames: deque = deque(maxlen=PITCH_KEEP)  # (frame, samples) of the last frames
        self.tonal = Recent(RECALL_FRAMES)  # the share of the power in lasting peaks (module doc)
        band = (freqs >= TONAL_HZ[0]) & (freqs <= TONAL_HZ[1])
        self.tonal_bins = np.flatnonzero(band)
        self._peaks: list = []  # the last TONAL_LAST - 1 frames' spectral peaks
        # the input's level (module docstring): each frame's power where it has sound, over the
        # last LEVEL_S, and the gain (dB) the analysis hears it with
        self._powers: deque = deque(maxlen=int(LEVEL_S * bm.FPS))
        self._heard = 0  # the frames with sound among them
        self.gain_db: float | None = None  # None: no music heard yet (or not for LEVEL_S)
        self.level_db: float | None = None  # the input's level then (dBFS)
        self.last_level_db: float | None = None  # and the last one heard, through silences
        self._fresh = False  # the gain follows the level at once (the music's first frames)

    def _gain(self, rms: float) -> float:
        """The gain (linear) the analysis hears a frame of ``rms`` with: what brings the input's
        level, the mean power of its loudest ``LEVEL_TOP`` frames of the last ``LEVEL_S``, to
        ``LEVEL_REF_DB``, within ``LEVEL_RANGE_DB``; it follows a change by at most
        ``LEVEL_SLEW_DB`` a frame (a crescendo's worth), but the level so far at once for the
        first ``LEVEL_FRAMES`` with sound after ``LEVEL_S`` of none (module docstring)."""
        sound = not _silent(rms)
        if len(self._powers) == self._powers.maxlen and self._powers[0][1]:
            self._heard -= 1
        self._powers.append((rms * rms, sound))
        self._heard += sound
        if self._heard == 0:
            self.gain_db = self.level_db = None  # the next music is heard afresh
            self._fresh = False
            return 1.0
        # the loudest frames, whichever the gate let in: the same frames at any input level
        top = heapq.nlargest(LEVEL_TOP, (q for q, _sound in self._powers))
        self.level_db = 10 * math.log10(max(sum(top) / len(top), 1e-24))
        self.last_level_db = self.level_db
        want = min(LEVEL_RANGE_DB, max(-LEVEL_RANGE_DB, LEVEL_REF_DB - self.level_db))
        if self.gain_db is None or (self._heard < LEVEL_FRAMES and self._fresh):
            self.gain_db = want  # the music's first frames: the level so far, at once
            self._fresh = True
        else:
            self._fresh = False
            step = max(-LEVEL_SLEW_DB, min(LEVEL_SLEW_DB, want - self.gain_db))
            self.gain_db += step
        return 10 ** (self.gain_db / 20)

    def push(self, y):
        """Append mono samples (22,050 Hz); return the new frames' activations ``(k, 3)`` and
        the index of the first of them."""
        import numpy as np

        first = self.frame
        self.buf = np.concatenate([self.buf, np.asarray(y, np.float32)])
        segs, gains = [], []
        while (self.frame * bm.HOP + bm.FRAME) - self.start <= len(self.buf):
            a = self.frame * bm.HOP - self.start
            seg = self.buf[a : a + bm.FRAME]
            hop = seg[bm.FRAME // 2 - bm.HOP // 2 : bm.FRAME // 2 + bm.HOP // 2]
            rms = float(np.sqrt(np.mean(hop.astype(np.float64) ** 2)) + 1e-12)
            self.rms.append(rms)  # the input's own level: silence, rest and loudness use it
            gain = self._gain(rms)  # the level is measured either way
            gains.append(gain if self.level else 1.0)
            segs.append(seg)
            self._frames.append((self.frame, seg.copy()))
            self.frame += 1
        keep = self.frame * bm.HOP - self.start
        if keep > 0:
            self.buf = self.buf[keep:]
            self.start += keep
        if not segs:
            return np.zeros((0, 3), np.float32), first
        mag = bm.magnitudes(np.asarray(segs), self.win)
        bands = mag @ self.fb  # as the input comes
        g = np.asarray(gains, np.float32)[:, None]  # heard at the level of LEVEL_REF_DB
        s = np.log10(bands * g + 1.0)  # bm.log_spectrum's
        self.tonal.extend(self._tonality(mag))
        # the flux against the frame before heard with this frame's gain: a change of gain is
        # no onset (with the gain moving 0.1 dB a frame, every band's log rose or fell 0.005)
        d = np.empty_like(s)
        d[0] = 0.0 if self.prev is None else np.maximum(s[0] - np.log10(self.prev * g[0] + 1), 0)
        d[1:] = np.maximum(s[1:] - np.log10(bands[:-1] * g[1:] + 1.0), 0)
        self.prev = bands[-1]
        self.flux.extend(float(v) for v in d.sum(1))
        self.bass.extend(float(v) for v in d[:, : self.nbass].sum(1))
        self.pitch.extend(float(v) for v in yin(np.asarray(segs), bm.SR))
        acts, self.state = bm.network(np.hstack([s, d]), self.state)
        return acts, first

    def pitch_under(self, f: int, ringing_hz: float) -> float:
        """Frame ``f``'s pitch (Hz; 0 where none is clear, or the frame is no longer kept) with
        a note of ``ringing_hz`` cancelled: the frame less itself delayed by that note's period (a
        comb filter whose zeros fall on all its partials; a fractional period by linear
        interpolation), then :func:`yin` on what is left. The cancellation model of de Cheveigne
        ("Separation of concurrent harmonic sounds: fundamental frequency estimation and a
        time-domain cancellation model of auditory processing", JASA 93, 1993): where a hall's
        reverberation, or a held note, sounds the note before under the next, YIN alone finds
        neither, or their common undertone. Where less than ``RING_LEFT_DB`` of the frame's
        power is left (the comb's doubling of the rest allowed for), the frame held only the
        note cancelled: no pitch."""
        import numpy as np

        x = next((seg for g, seg in reversed(self._frames) if g == f), None)
        if x is None or not ringing_hz > 0:
            return 0.0
        period = bm.SR / ringing_hz
        n, frac = int(period), period - int(period)
        x = np.asarray(x, np.float64)
        if len(x) - n - 1 < 1024:  # longer than the frame allows (under 57 Hz)
            return 0.0
        delayed = (1.0 - frac) * x[1 : len(x) - n] + frac * x[: len(x) - n - 1]
        left = x[n + 1 :] - delayed
        # the comb doubles the power of what it does not cancel, on average
        if np.mean(left**2) < 2.0 * np.mean(x**2) * 10 ** (RING_LEFT_DB / 10):
            return 0.0  # nothing but the note cancelled
        return float(yin(left[None, :], bm.SR)[0])

    def _tonality(self, mag) -> list[float]:
        """Each frame's share of its power (``TONAL_HZ``) in spectral peaks that are peaks in
        the ``TONAL_LAST`` frames to it too: partials that last (a note's, sung or played, a
        chord's) rather than noise's peaks, which move from frame to frame (applause, a crowd,
        a drum's hit). Music with a pitch: 0.2-0.65 a second's median; applause and drums alone:
        0.01-0.06 (module docstring)."""

        power = mag[:, self.tonal_bins] ** 2
        inner = power[:, 1:-1]
        peaks = (inner > power[:, :-2]) & (inner > power[:, 2:])
        out = []
        for k in range(len(power)):
            last = peaks[k]
            for prev in self._peaks:
                last = last & prev
            total = float(inner[k].sum())
            out.append(float(inner[k][last].sum()) / total if total > 0 else 0.0)
            self._peaks = (self._peaks + [peaks[k]])[-(TONAL_LAST - 1) :]
        return out


def yin(
    frames,
    sr: int,
    fmin: float = PITCH_FMIN,
    fmax: float = PITCH_FMAX,
    threshold: float = PITCH_THRESHOLD,
    width: int = 1024,
):
    """The fundamental frequency (Hz; 0 where none is clear) of each frame's middle ``width``
    samples, by YIN (de Cheveigne and Kawahara, "YIN, a fundamental frequency estimator for
    speech and music", JASA 2002): the difference function (from the autocorrelation by FFT),
    its cumulative-mean normalisation, the first dip under ``threshold`` (its local minimum,
    refined by a parabola). Causal: a frame's pitch needs only that frame's samples. Measured
    on the real singing clip (vocadito): the median pitch of each annotated note within 50 cents
    for 58 of 59 (annotator A1) and 64 of 64 (A2) notes, at 0.006 of a core."""
    import numpy as np

    frames = np.asarray(frames, np.float64)
    if frames.ndim != 2 or not len(frames):
        return np.zeros(0)
    a = (frames.shape[1] - width) // 2
    x = frames[:, a : a + width]
    tmax, tmin = int(sr / fmin), max(2, int(sr / fmax))
    spec = np.fft.rfft(x, 2 * width, axis=1)
    r = np.fft.irfft(spec * np.conj(spec), 2 * width, axis=1)[:, : tmax + 2]
    e = np.concatenate([np.zeros((len(x), 1)), np.cumsum(x**2, axis=1)], 1)
    taus = np.arange(tmax + 2)
    d = e[:, width - taus] + (e[:, -1:] - e[:, taus]) - 2 * r  # sum (x_j - x_{j+tau})^2
    d[:, 0] = 0.0
    mean = np.cumsum(d[:, 1:], 1) / np.arange(1, tmax + 2)
    dn = np.ones_like(d)
    dn[:, 1:] = d[:, 1:] / np.maximum(mean, 1e-12)
    out = np.zeros(len(x))
    below = dn[:, tmin:tmax] < threshold
    for i in np.nonzero(below.any(1))[0]:
        row = dn[i]
        t = tmin + int(np.argmax(below[i]))
        while t + 1 < tmax and row[t + 1] < row[t]:
            t += 1
        den = row[t - 1] - 2 * row[t] + row[t + 1]
        out[i] = sr / (t + (0.5 * (row[t - 1] - row[t + 1]) / den if den else 0.0))
    return out


class OnlineBeats:
    """The forward pass of the beat-pointer model, one frame at a time (module docstring).
    ``tempo_lambda``: the tempo-change penalty, ``exp(-tempo_lambda |ratio - 1|)``."""

    def __init__(self, fps: int = bm.FPS, tempo_lambda: float = bm.TEMPO_LAMBDA):
        import numpy as np

        self.fps = fps
        iv = np.unique(
            np.round(np.linspace(60 * fps / bm.MAX_BPM, 60 * fps / bm.MIN_BPM, 400)).astype(int)
        )
        self.intervals = iv
        self.off = np.concatenate([[0], np.cumsum(iv)[:-1]])
        self.n = int(iv.sum())
        self.phase = np.concatenate([np.arange(m) for m in iv])
        self.ivl = np.repeat(iv, iv)
        self.beat_region = self.phase < self.ivl / bm.OBS_LAMBDA
        self.last = self.off + iv - 1
        trans = -tempo_lambda * np.abs(iv[None, :] / iv[:, None] - 1)
        trans = np.exp(trans - trans.max(1, keepdims=True))
        self.trans = trans / trans.sum(1, keepdims=True)
        self.alpha = np.full(self.n, 1.0 / self.n)
        self.t = -1  # last frame seen
        self.ahead = (self.ivl - self.phase).astype(np.int64)  # each state's frames to its beat
        self.box = np.ones(2 * AHEAD_SMOOTH + 1)
        self.loglik = 0.0  # log p(this frame's observation | the frames before), last update
        self.mass = np.zeros(int(self.ahead.max()) + 1)  # posterior of the frames to the beat
        self.log_ivl = np.log(self.ivl)
        self.held = 0  # frames in a row the beat has been held
        self.damp = TEMPO_DAMP  # the share a far tempo keeps each frame while the beat is held
        self.far_given = None  # the states far from a tempo given (:meth:`give`), if any

    def filter(self, act_beat: float, hold: bool = False) -> None:
        """Take one frame's beat probability (beat or downbeat): the posterior, its marginal
        of the frames to the next beat (:attr:`mass`) and the frame's :attr:`loglik`.
        ``hold``: the beat is heard and danced to; after ``TEMPO_HOLD_AFTER_S`` of that, the
        tempi far from the posterior's are damped (module docstring)."""
        import numpy as np

        a = self.alpha
        new = np.empty_like(a)
        new[1:] = a[:-1]
        new[self.off] = a[self.last] @ self.trans
        p = min(max(float(act_beat), 1e-6), 1 - 1e-6)
        obs = np.where(self.beat_region, p, (1 - p) / (bm.OBS_LAMBDA - 1))
        new *= obs**OBS_POWER
        s = new.sum()
        self.loglik = float(np.log(s)) if s > 0 else -50.0
        self.alpha = new / s if s > 0 else np.full(self.n, 1.0 / self.n)
        self.t += 1
        self.held = self.held + 1 if hold else 0
        if self.held >= TEMPO_HOLD_AFTER_S * self.fps:
            centre = float(self.alpha @ self.log_ivl)
            far = np.abs(self.log_ivl - centre) > math.log(TEMPO_BAND)
            self.alpha[far] *= self.damp
            self.alpha /= self.alpha.sum()
        if self.far_given is not None:
            self.alpha[self.far_given] *= TEMPO_GIVEN_DAMP
            self.alpha /= self.alpha.sum()
        # when the next beat comes: the likeliest time to it over all tempi (the posterior's
        # marginal, pooled over +-AHEAD_SMOOTH frames), not the likeliest single state: states
        # of nearby tempi that agree on the beat's time support it together
        self.mass = np.convolve(
            np.bincount(self.ahead, weights=self.alpha, minlength=len(self.mass)), self.box, "same"
        )
        self.mass[0] = 0.0  # a beat is at least a frame ahead

    def accent(
        self, frames_ago: int, gain: float, win: int, interval: float = 0.0, tol: float = 0.0
    ) -> None:
        """Weigh by ``gain`` the states that had a beat within ``win`` frames of the frame
        ``frames_ago`` frames back (a long note's onset: :meth:`LiveDance._accent`); with an
        ``interval`` (frames), only those whose beat interval is within ``tol`` (a share) of it.
        A state's phase then was its phase now less ``frames_ago`` (modulo its interval: a tempo
        changes only at a beat, and within a beat or two it has hardly changed). The
        time-to-beat marginal follows at the next :meth:`filter`."""
        at = self._beat_then(frames_ago, win)
        if interval > 0:
            at &= self._at_interval(interval, tol)
        self.alpha[at] *= gain
        self.alpha /= self.alpha.sum()

    def tempo(self, interval: float, tol: float, gain: float, agos=(), win: int = 0) -> None:
        """Weigh by ``gain`` the states whose beat interval is within ``tol`` (a share) of
        ``interval`` (frames), whatever their phase (:meth:`LiveDance._interval_heard`); with
        onsets ``agos`` frames back, by ``1 + (gain - 1) share**2`` instead, ``share`` the
        share of those onsets that were within ``win`` frames of one of the state's beats (a
        state's phase then: :meth:`accent`)."""
        import numpy as np

        at = np.flatnonzero(self._at_interval(interval, tol))
        if len(agos):
            on = sum(self._beat_then(a, win, at).astype(float) for a in agos)
            self.alpha[at] *= 1.0 + (gain - 1.0) * (on / len(agos)) ** 2
        else:
            self.alpha[at] *= gain
        self.alpha /= self.alpha.sum()

    def give(self, interval: float | None) -> None:
        """A tempo given (``interval``, frames a beat): from now on, every frame, the states whose
        beat interval is further than ``TEMPO_GIVEN_BAND`` from it keep ``TEMPO_GIVEN_DAMP`` of
        their posterior (:meth:`filter`; module docstring). ``None``: no tempo given."""
        import numpy as np

        if interval is None:
            self.far_given = None
            return
        self.far_given = np.abs(self.log_ivl - math.log(interval)) > math.log(TEMPO_GIVEN_BAND)

    def tapped(self, frames_ago: int, gain: float, sigma: float) -> None:
        """Weigh the states by how near one of their beats was to a tap ``frames_ago`` frames
        back (their phase then: :meth:`accent`): by ``1 + (gain - 1) exp(-d**2 / 2 sigma**2)``,
        ``d`` the frames from the tap to the state's nearest beat then."""
        import numpy as np

        d = (self.phase - frames_ago) % self.ivl
        d = np.minimum(d, self.ivl - d)
        self.alpha *= 1.0 + (gain - 1.0) * np.exp(-0.5 * (d / sigma) ** 2)
        self.alpha /= self.alpha.sum()

    def reseed(self, interval: float, tol: float, frames_ago: int, win: int, share: float) -> None:
        """Move ``share`` of the posterior, evenly, onto the states whose beat interval is
        within ``tol`` (a share) of ``interval`` (frames) and that had a beat within ``win``
        frames of the frame ``frames_ago`` back (:meth:`accent`): a jump to a tempo the
        transitions would never reach, a compound meter's beat (:meth:`LiveDance._meter`). The
        held tempo (:meth:`filter`) is released."""
        import numpy as np

        at = self._at_interval(interval, tol) & self._beat_then(frames_ago, win)
        if not at.any():
            return
        add = np.zeros_like(self.alpha)
        add[at] = 1.0 / at.sum()
        self.alpha = (1.0 - share) * self.alpha + share * add
        self.held = 0

    def _beat_then(self, frames_ago: int, win: int, states=slice(None)):
        """Which ``states`` (all, or an index) had a beat within ``win`` frames of the frame
        ``frames_ago`` frames back (their phase now less ``frames_ago``, modulo their
        interval: :meth:`accent`)."""
        return (self.phase[states] - frames_ago + win) % self.ivl[states] <= 2 * win

    def _at_interval(self, interval: float, tol: float):
        """The states whose beat interval is within ``tol`` (a share) of ``interval`` (frames)."""
        import numpy as np

        return np.abs(self.ivl / interval - 1.0) <= tol

    def interval_at(self, j: int) -> float:
        """The posterior's mean beat interval (frames) of the states ``j`` frames from a beat."""
        import numpy as np

        near = np.abs(self.ahead - j) <= AHEAD_SMOOTH
        w = self.alpha[near]
        return float((self.ivl[near] * w).sum() / w.sum()) if w.sum() > 0 else float(self.ivl[0])


class TwoTempoBeats:
    """Two :class:`OnlineBeats` on the same observations, a supple and a stiff tempo
    (``TEMPO_LAMBDAS``), their predictions of the next beat averaged with weights from how well
    each predicted the last ``MODEL_WINDOW_S`` of observations, each starting every frame from
    its posterior mixed with the other's by ``MODEL_SWITCH`` (module docstring)."""

    def __init__(self, fps: int = bm.FPS, lambdas=TEMPO_LAMBDAS):
        self.models = [OnlineBeats(fps, lam) for lam in lambdas]
        self.diffs: deque[float] = deque(maxlen=int(MODEL_WINDOW_S * fps))
        self.weight = 0.5  # the supple model's, after the last update

    def update(self, act_beat: float, hold: bool = False) -> tuple[float, float, float]:
        """Take one frame's beat probability (``hold``: :meth:`OnlineBeats.filter`); return
        (frames to the next beat, beat interval in frames, the posterior mass of that time)."""
        import numpy as np

        supple, stiff = self.models
        # interacting multiple models: each model starts the frame from its own posterior
        # mixed with the other's, as likely as the music is to have switched to it
        w, pi = self.weight, MODEL_SWITCH
        own_s, own_t = (1 - pi) * w, (1 - pi) * (1 - w)
        mix_s, mix_t = pi * (1 - w), pi * w  # from the other model into each
        a_s, a_t = supple.alpha, stiff.alpha
        supple.alpha = (own_s * a_s + mix_s * a_t) / (own_s + mix_s)
        stiff.alpha = (own_t * a_t + mix_t * a_s) / (own_t + mix_t)
        supple.filter(act_beat, hold)
        stiff.filter(act_beat, hold)
        self.diffs.append(supple.loglik - stiff.loglik)
        d = max(-50.0, min(50.0, sum(self.diffs) / MODEL_TEMPER))
        w = self.weight = 1.0 / (1.0 + math.exp(-d))
        mass = w * supple.mass + (1.0 - w) * stiff.mass
        j = int(np.argmax(mass))
        ivl = w * supple.interval_at(j) + (1.0 - w) * stiff.interval_at(j)
        return float(j), ivl, float(mass[j])

    def accent(
        self, frames_ago: int, gain: float, win: int, interval: float = 0.0, tol: float = 0.0
    ) -> None:
        """:meth:`OnlineBeats.accent` in both models."""
        for m in self.models:
            m.accent(frames_ago, gain, win, interval, tol)

    def tempo(self, interval: float, tol: float, gain: float, agos=(), win: int = 0) -> None:
        """:meth:`OnlineBeats.tempo` in both models."""
        for m in self.models:
            m.tempo(interval, tol, gain, agos, win)

    def tapped(self, frames_ago: int, gain: float, sigma: float) -> None:
        """:meth:`OnlineBeats.tapped` in both models."""
        for m in self.models:
            m.tapped(frames_ago, gain, sigma)

    def reseed(self, interval: float, tol: float, frames_ago: int, win: int, share: float) -> None:
        """:meth:`OnlineBeats.reseed` in both models."""
        for m in self.models:
            m.reseed(interval, tol, frames_ago, win, share)

    def give(self, interval: float | None) -> None:
        """:meth:`OnlineBeats.give` in both models."""
        for m in self.models:
            m.give(interval)

    def damping(self, share: float) -> None:
        """The share of its posterior a tempo far from the held one keeps each frame, in both
        models (:meth:`OnlineBeats.filter`)."""
        for m in self.models:
            m.damp = share

    def restart(self) -> None:
        """Both models' posteriors as at the start, every tempo and phase alike, and their
        weights even: the next song starts free (:meth:`LiveDance._watch`)."""
        for m in self.models:
            m.alpha[:] = 1.0 / m.n
            m.held = 0
        self.diffs.clear()
        self.weight = 0.5


@dataclass
class LiveCommand:
    beat: float  # the predicted beat it should land on (s, input clock)
    send: float  # when it leaves (s, input clock)
    land: float  # when the servos are on its targets, by the servo model (s)
    targets: dict[str, float]
    data: bytes = b""  # its bytes (on a ramp controller, its frames' joined)


@dataclass
class LiveDance:
    """Online choreography on predicted beats, sent through ``driver`` (open) at their lead."""

    robot: object
    driver: object
    log: object = None
    amplitude: float = AMPLITUDE_DEG
    sent: Recent = field(default_factory=lambda: Recent(RECALL_EVENTS))  # the last moves
    beats_heard: list = field(default_factory=list)  # (frame time, act) where a beat was taken
    pose: dict = field(default_factory=dict)
    count: int = 0
    lost: bool = False
    lost_why: str = ""  # "quiet" (the activation stays low) or "unclear" (no salient beat)
    salience: float | None = None  # of the latest predicted beats (module docstring)
    onset_salience: float | None = None  # the onsets' at those beats (module docstring)
    pulse: float | None = None  # the flux's periodicity at the tracked beat (module docstring)
    sways: int = 0
    lost_events: list = field(default_factory=list)  # (time s, "beat_lost" | "beat_found")
    resting: bool = True
    loudest: float = 1e-6
    dropped_s: float = 0.0  # input the sound card dropped, heard as silence (listen_device)
    input_delay: float = 0.0  # s from a sample's capture to its block's analysis (listen_device)
    tempo: float | None = None  # the music's tempo given, roughly (bpm; module docstring)
    count_in: int = 0  # beats an operator counts in, tapped in a silence (0: none)
    idle: str = "none"  # at rest in a silence: "none" (still at home) or "breathing"
    auto_gain: bool = False  # hear the input at LEVEL_REF_DB whatever its level (BeatStream)

    def __post_init__(self):
        self.joints = list(self.robot.dance_joints)
        self.pose = dict(self.robot.home)
        self.stream = BeatStream(level=self.auto_gain)
        self.beats = TwoTempoBeats(fps=bm.FPS * UPSAMPLE)
        self._give(None if self.tempo is None else check_tempo(self.tempo))
        self.given = self.tempo  # the tempo given at the start; taps replace it for a song
        self.count_in = check_count_in(self.count_in)
        self.downbeat: tuple[float, float] | None = None  # counted in: (beat s, interval s)
        self.awaiting: float | None = None  # moved on it: the music is due by then (s)
        self.heard_since = 0.0  # the frame (s) the music was first heard after a silence
        self.idle = check_idle(self.idle)
        self.rest_until = 0.0  # the slow way home lands by then (s): breathing starts after
        self.breath_from: float | None = None  # this rest's first breath (s)
        self.breaths = 0
        from ..motion.ambient import breathing_joints

        self.breathers = breathing_joints(self.robot)
        self._noise = None  # the breath's Perlin noise (motion.ambient), made at the first breath
        self._last_breath = -1e9
        self._next = 1.0 / bm.FPS  # s until the next frame is heard (feed)
        self._level_peak = 0.0  # the loudest frame's RMS since the last level said
        self.taps: list[float] = []  # the last series of taps (s, input clock): :meth:`tap`
        self.series = 0  # taps in the series so far that set the tempo
        self.tapped_at = -1e9  # the last tap that set the tempo
        self.lost_at = 0  # the frame from which a beat lost as quiet may be found again
        self.prev_obs = 0.0
        self.last_beat = -1e9  # the last beat moved on, or said with no move
        self.last_judged = -1e9  # the last beat judged (:meth:`_judge`)
        self.acts = Recent(RECALL_FRAMES)  # the network's beat activation per frame heard
        self.predicted = Recent(RECALL_EVENTS)  # the predicted beats that came due (s)
        self.pulses: deque[float] = deque(maxlen=PULSE_BEATS)  # :meth:`_periodicity`'s
        self.short_pulses: deque[float] = deque(maxlen=PULSE_SHORT_BEATS)  # with no music heard
        self.last_sway = -1e9
        self.onsets = Recent(RECALL_EVENTS)  # (time s, flux) of each onset heard
        self.last_onset = -(10**9)
        self.long_notes: deque[float] = deque(maxlen=ACCENT_RECALL)  # onsets (s) of long notes
        self.meter_notes: deque[float] = deque(maxlen=METER_NOTES)  # and of the metre's ones
        self.streak = 0  # regular long notes in a row, the last one included
        self.regular_notes: deque[float] = deque(maxlen=2 * CLEAR_BEATS)  # their onsets (s)
        self._prev_long = True  # whether the note before the last onset's was a long one
        self._cur_long = False  # and the last onset's
        self.compound: tuple[float, float] | None = None  # (beat interval s, until s): _meter
        self.melody = Recent(RECALL_EVENTS)  # (time s, MIDI pitch) at each onset
        self._melody_t = Recent(RECALL_EVENTS)  # their times, for a bisection
        self._own_t = Recent(RECALL_EVENTS)  # of those, the ones YIN heard in the frames alone
        self._pending_own = False  # whether the pending onset's pitch has a frame of its own
        self._pending: tuple[float, int, list] | None = None  # an onset waiting for its pitch
        self.bpm = 0.0
        self._tempo_heard: tuple[float, float] | None = None  # the last (onset s, interval s)
        caps = self.caps = self.driver.capabilities()
        self.latency = caps.latency
        self.tx = caps.tx_time([j.name for j in self.joints]) if caps.tx_time else 0.0
        self.wire_free = -1e9  # when the last command sent has left the wire (input clock)
        self.last_land = -1e9  # when the last move on a beat lands (input clock)

    def _say(self, kind: str, t: float, **extra) -> None:
        if self.log is not None:
            self.log.write({"t": round(t, 6), "kind": kind, **extra})

    def feed(self, y, now: float, send=None) -> None:
        """Take the samples that arrived by ``now`` (s, input clock). ``send(cmd)`` transmits a
        command at its time (default: at once).

        A move is decided at the last frame heard before it must leave. The frames of one block
        are heard together, and the next block comes about a block later: so at a block's last
        frame a move that must leave before the next block is decided now and sent at its time,
        not passed over (a sound card that gives 100 ms blocks made the robot miss every beat
        whose move had to leave in the 80 ms after a block: at 120 bpm with a lead of 145 ms,
        all of them)."""
        acts, first = self.stream.push(y)
        fps = bm.FPS
        tfps = fps * UPSAMPLE  # the tracker's frames: the activation interpolated
        block = max(1.0 / fps, len(y) / bm.SR)  # until the next block, about (s)
        for i, row in enumerate(acts):
            f = first + i
            a = float(row[0] + row[1])
            # at rest, a silent frame says nothing of the beat: every state alike (the beat's
            # share of the states), not the network's near-zero, which would leave the slowest
            # tempi (the fewest beats to miss) the likeliest when the music comes back
            rms = self.stream.rms[f] if f < len(self.stream.rms) else 0.0
            quiet = self.resting and _silent(rms)
            obs = 1.0 / bm.OBS_LAMBDA if quiet else self._observation(f, a)
            for u in range(UPSAMPLE):
                ahead, ivl, _ = self.beats.update(
                    self.prev_obs + (obs - self.prev_obs) * (u + 1) / UPSAMPLE,
                    hold=not (self.lost or self.resting),
                )
            self.prev_obs = obs
            t_frame = f / fps
            # when this frame could be known: its last sample in, and not before the samples
            # it came with (a block, a resampler's delay), then the input's own delay
            t_known = max(t_frame + LATENCY_S, now) + self.input_delay
            # the next frame: in this block, or about a block on (docstring)
            self._next = 1.0 / fps if i < len(acts) - 1 else block
            self.acts.append(a)
            self._watch(f, t_known, send)
            if self.lost and not self.resting and t_known - self.last_sway >= SWAY_S:
                self._sway(f, t_known, send)
            if self.resting and self.idle == "breathing":
                self._breathe(t_known, send)
            self._onset(f, t_known)
            self._pitch(f, t_known)
            self._accent(f)
            self.bpm = 60.0 * tfps / ivl
            beat, ivl_s = t_frame + ahead / tfps, ivl / tfps
            if self.downbeat is not None:
                self._downbeat(f, t_known, send)
            targets = self._targets(f)
            # the beat coming due is judged (its clarity, the activation there) at the moment
            # a move at the speed limits would leave for it, as the tuning was made on
            self._judge(f, t_known, beat, ivl_s, self._judge_lead(targets))
            lead = self._lead(targets)
            # the first predicted beat not yet served that a move can land on: it leaves no
            # earlier than now, than the wire is free and than the last move has landed (a
            # lead longer than a beat, or a slow wire, passes over the beats it cannot make)
            earliest = max(t_known, self.wire_free, self.last_land)
            shortened = 1.0
            served = beat - self.last_beat < SERVED * ivl_s  # the next beat has had its move
            k = int(served)
            if earliest + lead > beat + k * ivl_s:
                # a move that no longer fits before the beat it was waiting for (its lead grew
                # at the last frame: a louder beat or a higher note heard) is made shorter, if
                # SHORTEN_MIN of it still fits, rather than passing over the beat
                short = self._shortened(targets, beat + k * ivl_s - earliest)
                if short is not None:
                    targets, shortened = short
                    lead = self._lead(targets)
                else:
                    k = max(k, math.ceil((earliest + lead - beat) / ivl_s - 1e-9))
            target = beat + k * ivl_s
            if target - lead > t_known + self._next:
                continue  # not due yet: the prediction may still be refined
            if self.lost or self.resting or self._hushed(f, ivl_s):
                continue  # no move: the beat is said when it is judged
            passed = k - int(served)
            at = max(target - lead, t_known)
            self._commit(target, at, targets, send, passed, shortened)

    def _judge(self, f: int, t_known: float, beat: float, ivl_s: float, lead: float) -> None:
        """The next predicted beat not yet judged, at the last frame heard before a move at the
        speed limits (``lead``, :meth:`_judge_lead`) would leave for it: its clarity
        (:meth:`_clarity`, on the beat as the tracker now predicts it), and the activation where
        a move was taken for it (the beat lost as quiet: :meth:`_watch`). Its move, sent by the
        servos' whole lead, left before (:meth:`feed`); a beat with none (resting, lost, the
        music ended) is said now. Until December 2026 a beat was judged when its move left,
        which was this moment: a move's lead counted no acceleration."""
        k = int(beat - self.last_judged < 0.5 * ivl_s)
        target = beat + k * ivl_s
        if target - lead > t_known + self._next:
            return
        self.last_judged = target
        if self.resting:  # at rest nothing is judged: the next song is heard afresh
            moved = False
        else:
            self._clarity(f, t_known)
            self.predicted.append(target)
            moved = bool(len(self.sent)) and abs(self.sent[-1].beat - target) < 0.5 * ivl_s
            if moved:
                self._taken(target)
        if moved or target - self.last_beat < 0.5 * ivl_s:
            return
        if len(self.sent) and self.sent[-1].beat > target:
            return  # passed over: the move in flight is for a later beat
        hush = self._hushed(f, ivl_s)
        self.last_beat = target
        self._say(
            "beat",
            target,
            bpm=round(self.bpm, 2),
            moved=False,
            known=round(t_known, 6),
            **({"hushed": True} if hush and not (self.lost or self.resting) else {}),
        )

    def _taken(self, beat: float) -> None:
        """A beat moved on, with the activation of the last frames heard (the beat lost as
        quiet: :meth:`_watch`)."""
        self.beats_heard.append((beat, max(self.acts[-10:], default=0.0)))
        del self.beats_heard[:-LOST_BEATS]  # all that is read of it

    def _hushed(self, f: int, interval: float) -> bool:
        """Whether the music has ended: the last ``HUSH_FRAMES`` frames below ``SILENCE_DB`` and
        no onset for ``HUSH_BEATS`` beats of ``interval`` (s): a last chord held and died away,
        not a band's stop on a beat (module docstring). No move is decided then; the robot holds
        its pose on the beat, as a dancer does when the song is over."""
        if (f - self.last_onset) / bm.FPS <= HUSH_BEATS * interval:
            return False
        rms = self.stream.rms[max(0, f + 1 - HUSH_FRAMES) : f + 1]
        return len(rms) == HUSH_FRAMES and _silent(max(rms))

    def _give(self, bpm: float | None) -> None:
        """The tempo given (:attr:`tempo`, bpm; ``None``: none) and the tracker kept near it."""
        self.tempo = bpm
        self.beats.give(None if bpm is None else 60.0 * bm.FPS * UPSAMPLE / bpm)

    @property
    def heard_s(self) -> float:
        """The time of the last frame heard (s, input clock)."""
        return (len(self.acts) - 1) / bm.FPS

    def tap(self, t: float) -> bool:
        """A beat tapped by an operator at ``t`` (s, input clock; heard by now): the tempo and the
        phase tapped (module docstring). A tap more than ``TAP_SERIES_GAP_S`` after the last
        starts a new series. From a series' second tap, its last ``TAP_RECALL`` taps are
        numbered by beats (their time from the first over the median interval, rounded; a
        double tap's second is dropped, a beat missed is skipped) and the least-squares line
        through them gives the beat interval and the last beat's time, each tap's error
        averaged out; that tempo is the tempo given (:attr:`tempo`, until the next series or a
        silence) and, for a series' first ``TAP_MOVES`` taps that set it, ``TAP_SHARE`` of the
        posterior moves to it with a beat at that time; a later tap weighs the posterior
        instead, by how near each state's beat was to it (:meth:`OnlineBeats.tapped`).
        Returns whether the tap set the tempo: not the first of a series, nor a series whose
        tempo lies outside the tracker's range (logged as ``tap``, with the tempo and the beat
        where it was set)."""
        import numpy as np

        if self.taps and not 0.0 < t - self.taps[-1] <= TAP_SERIES_GAP_S:
            self.taps.clear()  # a new series (or a tap out of order: it starts one)
            self.series = 0
        self.taps.append(t)
        del self.taps[:-TAP_RECALL]
        interval, beat = 0.0, t
        if len(self.taps) >= 2:
            ts = np.asarray(self.taps)
            k = np.round((ts - ts[0]) / max(float(np.median(np.diff(ts))), 1e-3))
            keep = np.r_[True, np.diff(k) > 0]  # a beat's first tap: a double tap's second out
            k, ts = k[keep], ts[keep]
            if len(ts) >= 2:
                interval, start = (float(x) for x in np.polyfit(k, ts, 1))
                beat = start + interval * float(k[-1])
        if not 60.0 / bm.MAX_BPM <= interval <= 60.0 / bm.MIN_BPM:
            self._say("tap", t, taps=len(self.taps))
            return False
        tfps = bm.FPS * UPSAMPLE
        ago = max(0, int(round((self.heard_s - beat) * tfps)))
        self._give(60.0 / interval)
        self.series += 1
        if self.series <= TAP_MOVES:
            win = int(round(TAP_WIN_S * tfps))
            self.beats.reseed(interval * tfps, PULSE_TEMPO_TOL, ago, win, TAP_SHARE)
        else:
            at = max(0, int(round((self.heard_s - t) * tfps)))
            self.beats.tapped(at, TAP_GAIN, TAP_SIGMA_S * tfps)
        self.compound = None  # a compound meter's hold released: the network is heard again
        self.tapped_at = t
        counted = int(k[-1]) + 1  # the beats the series has numbered
        if self.count_in and counted == self.count_in and self.resting:
            self.downbeat = (beat + interval, interval)  # the music comes in on the next beat
            self._say("count_in", t, beats=counted, downbeat=round(beat + interval, 6))
        if self.lost:  # an operator tapping along vouches for the beat (module docstring)
            self._find(t)
        self._say("tap", t, taps=len(self.taps), bpm=round(self.tempo, 2), beat=round(beat, 6))
        return True

    def _observation(self, f: int, act: float) -> float:
        """What the tracker observes at frame ``f``: the network's beat probability ``act``,
        ``BASS_SHARE`` of it replaced by the bass's onset strength there (its flux over its
        largest in the last ``BASS_NORM_S``, or over ``BASS_FLOOR`` if that is larger, so that
        a quiet input's noise does not count as onsets); module docstring. While one line is
        heard (:meth:`_one_line`) and its note has been held for more than ``HELD_BEATS`` beats
        (no onset since, none at this frame), the frame says nothing: an observation that weighs
        every state alike (a held note, module docstring)."""
        if self._held(f) or (self.compound is not None and f / bm.FPS < self.compound[1]):
            return 1.0 / bm.OBS_LAMBDA
        bass = self.stream.bass  # filled with the frame's activations, in the same push
        top = max(max(bass[max(0, f - int(BASS_NORM_S * bm.FPS)) : f + 1]), BASS_FLOOR)
        return min(1.0, (1.0 - BASS_SHARE) * act + BASS_SHARE * bass[f] / top)

    def _held(self, f: int) -> bool:
        """Frame ``f`` lies in one line's note held for more than ``HELD_BEATS`` beats (at the
        tempo heard): no onset since the last, none at ``f`` (:meth:`_is_onset`), and the note
        still sounds, its level within ``HELD_SOUNDING_DB`` of its attack's (the loudest of its
        first ``PITCH_FRAMES`` frames). A rest is not a held note: a singer breathes there, and
        the next phrase's onset may come at any time."""
        if self.bpm <= 0 or f - self.last_onset <= HELD_BEATS * 60.0 * bm.FPS / self.bpm:
            return False
        if not self._one_line() or self._is_onset(f):
            return False
        rms = self.stream.rms
        attack = max(rms[self.last_onset : self.last_onset + PITCH_FRAMES], default=0.0)
        return attack > 0.0 and rms[f] >= attack * 10.0 ** (-HELD_SOUNDING_DB / 20.0)

    def _is_onset(self, f: int) -> bool:
        """Whether frame ``f`` is an onset (:meth:`_onset`), with nothing kept."""
        flux = self.stream.flux
        v = flux[f]
        if f - self.last_onset < ONSET_COMBINE or v <= 0.0:
            return False
        if v < max(flux[max(0, f - ONSET_MAX) : f + 1]):
            return False
        lo = max(0, f - ONSET_AVG)
        mean = sum(flux[lo : f + 1]) / (f + 1 - lo)
        return v >= mean + ONSET_DELTA * max(flux[max(0, f - 2 * bm.FPS) : f + 1])

    def _onset(self, f: int, t: float) -> None:
        """An onset at frame ``f`` when its spectral flux is no lower than the two frames before,
        over the last 0.4 s's mean by a tenth of the last 2 s's largest, and 40 ms after the last:
        no frame after it is needed (the online peak picking of madmom's onset detector, Boeck
        et al. 2012, its settings chosen on the real clips: module docstring). Its pitch is read
        in the frames that follow (:meth:`_pitch`)."""
        if not self._is_onset(f):
            return
        v = self.stream.flux[f]
        self.last_onset = f
        t_on = f / bm.FPS
        self.onsets.append((t_on, v))
        self._say("onset", t_on, strength=round(v, 3), known=round(t, 6))
        self._pending = (t_on, f + PITCH_FRAMES, [])
        self._pending_own = False
        self._interval_heard(t)

    def _interval_heard(self, t: float) -> None:
        """A changed tempo heard in the intervals between onsets (module docstring). Of every
        pair of the onsets of the last ``IOI_WINDOW_S`` (or ``IOI_WINDOW_BEATS`` at the
        tracker's tempo, if longer), those within ``IOI_TOL_S`` of a beat interval or of twice
        it count for it; where the interval ``IOI_NEAR`` to ``IOI_FAR`` from the tracker's (a
        share) that most count for has at least ``IOI_MIN_PAIRS`` and ``IOI_RATIO`` times as
        many as the tracker's (and one more), and the last one heard, in the window, agrees
        with it to within ``PULSE_TEMPO_TOL``, the tracker's states at it (their mean interval,
        to ``PULSE_TEMPO_TOL``), whatever their phase, are weighed by ``IOI_GAIN``. Only while
        a beat is danced to and one line is heard (:meth:`_one_line`)."""
        if self.bpm <= 0 or self.lost or self.resting or not self._one_line():
            return
        import numpy as np

        now, heard = self.onsets[-1][0], 60.0 / self.bpm
        window = max(IOI_WINDOW_S, IOI_WINDOW_BEATS * heard)
        recent = [o for o, _v in self.onsets[-128:] if o >= now - window]
        if len(recent) < IOI_MIN_PAIRS + 1:
            return
        ts = np.asarray(recent)
        gaps = (ts[None, :] - ts[:, None])[np.triu_indices(len(ts), 1)]

        def support(ivl):  # the pairs an interval, or twice it, apart
            ivl = np.atleast_1d(ivl)[:, None]
            return sum((np.abs(gaps - k * ivl) <= IOI_TOL_S).sum(1) for k in (1, 2))

        tried = np.arange(heard * (1 - IOI_FAR), heard * (1 + IOI_FAR) + 1e-9, IOI_STEP_S)
        tried = tried[np.abs(tried / heard - 1) >= IOI_NEAR]
        counts = support(tried)
        # the most pairs; of as many, the nearest the tracker's tempo
        best = max(range(len(tried)), key=lambda i: (counts[i], -abs(tried[i] - heard)))
        if counts[best] < IOI_MIN_PAIRS or counts[best] < IOI_RATIO * support(heard)[0] + 1:
            return
        one, two = (gaps[np.abs(gaps - k * tried[best]) <= IOI_TOL_S] / k for k in (1, 2))
        interval = float(np.concatenate([one, two]).mean())
        last, self._tempo_heard = self._tempo_heard, (now, interval)
        if last is None or now - last[0] > window or abs(interval / last[1] - 1) > PULSE_TEMPO_TOL:
            return  # not yet confirmed by the one before
        tfps = bm.FPS * UPSAMPLE
        if self._voiced() >= IOI_PHASE_VOICED:  # the tempo with a beat where its pairs' onsets are
            apart = np.abs(ts[:, None] - ts[None, :])[..., None] - np.array([1, 2]) * tried[best]
            paired = (np.abs(apart) <= IOI_TOL_S).any((1, 2))
            f = int(round(now * bm.FPS))
            agos = [(f - int(round(o * bm.FPS))) * UPSAMPLE for o in ts[paired]]
            win = int(round(ACCENT_WIN_S * tfps))
            self.beats.tempo(interval * tfps, PULSE_TEMPO_TOL, IOI_PHASE_GAIN, agos, win)
        else:
            self.beats.tempo(interval * tfps, PULSE_TEMPO_TOL, IOI_GAIN)
        pairs = int(counts[best])
        self._say("tempo", now, bpm=round(60.0 / interval, 2), pairs=pairs, known=round(t, 6))

    def _ringing(self, t_on: float) -> float | None:
        """The pitch (Hz) that may ring under the onset at ``t_on``: the last one heard, if at
        most ``RING_S`` before it and at least ``RING_OWN`` of the ``VOICED_RECENT`` onsets before
        it had a pitch YIN heard in their frames alone (one line: a quartet's voices are not
        cancelled into one; module docstring); else ``None``."""
        if not len(self.melody) or t_on - self.melody[-1][0] > RING_S:
            return None
        if len(self.onsets) <= VOICED_RECENT:
            return None
        since = self.onsets[-VOICED_RECENT - 1][0]
        if len(self._own_t) - _bisect_left(self._own_t, since) < RING_OWN:
            return None
        return 440.0 * 2 ** ((self.melody[-1][1] - 69) / 12)

    def _one_line(self) -> bool:
        """At least ``VOICED_SHARE`` of the last ``VOICED_RECENT`` onsets had a pitch: one line
        is heard, and the intervals between onsets are its rhythm's. Where few had one (dense
        polyphony), they interleave the voices."""
        return self._voiced() >= VOICED_SHARE * VOICED_RECENT

    def _voiced(self) -> int:
        """How many of the last ``VOICED_RECENT`` onsets had a pitch (none before as many)."""
        if len(self.onsets) < max(2, VOICED_RECENT):
            return 0
        since = self.onsets[-VOICED_RECENT][0]
        return len(self._melody_t) - _bisect_left(self._melody_t, since)

    def _accent(self, f: int) -> None:
        """A long note's onset accented in the tracker: the last onset heard was ``LONG_NOTE_S`` ago
        to the frame, or sooner where it is longer than the note before it (:meth:`_long_after`),
        and no other has come since (module docstring). It weighs the frames after this one (the
        move for this frame's beat has been planned). A long note ``ACCENT_BEATS`` (one, two or
        four) beats (at the tempo heard) after one of the last ``ACCENT_RECALL`` long notes, to
        within ``ACCENT_TOL_S``, or as far after the last one as that was after the one before, to
        within ``PULSE_TOL_S`` (at a beat's tempo: a pulse of long notes, which holds through a
        tempo change the tracker has not yet followed), is a regular one, weighed by
        ``ACCENT_GAIN_REGULAR``, or by ``ACCENT_GAIN_STREAK`` from the ``ACCENT_STREAK``-th regular
        one in a row (a run); any other by ``ACCENT_GAIN``. A pulse's tempo is told too: the states
        at its beat interval, to within ``PULSE_TEMPO_TOL``, with a beat at this note, weighed by
        ``PULSE_GAIN``. In a run, the onset before the long note, if ``SHORT_BEFORE`` of a beat or
        less before it, is made ``SHORT_PENALTY`` times less likely a beat."""
        since = f - self.last_onset  # frames since the last onset (:meth:`_onset`)
        if since == 0:
            self._prev_long, self._cur_long = self._cur_long, False
            return
        long_after = self._long_after()
        if since == long_after:
            self._long_note(f, since)
        if since == self._meter_after(long_after):  # a long note for the metre too (module doc)
            t = self.last_onset / bm.FPS
            self.meter_notes.append(t)
            self._meter(t, since)

    def _long_note(self, f: int, since: int) -> None:
        """The last onset, ``since`` frames before frame ``f``, is a long note: its accent
        (:meth:`_accent`)."""
        self._cur_long = True
        t = self.last_onset / bm.FPS
        ivl = 60.0 / self.bpm if self.bpm > 0 else 0.0
        longs = self.long_notes
        regular = ivl > 0 and any(
            abs(t - p - k * ivl) <= ACCENT_TOL_S for p in longs for k in ACCENT_BEATS
        )
        pulse = 0.0  # the beat interval (s) of a pulse of long notes the tracker has not heard
        if not regular and len(longs) >= 2:  # or a pulse of long notes, at any beat's tempo
            gap = t - longs[-1]
            regular = (
                60.0 / bm.MAX_BPM <= gap <= 60.0 / bm.MIN_BPM
                and abs(gap - (longs[-1] - longs[-2])) <= PULSE_TOL_S
            )
            pulse = (t - longs[-2]) / 2 if regular else 0.0
        longs.append(t)
        self.streak = self.streak + 1 if regular else 0
        if self.streak >= ACCENT_STREAK:
            gain = ACCENT_GAIN_STREAK
        else:
            gain = ACCENT_GAIN_REGULAR if regular else ACCENT_GAIN
        win = int(round(ACCENT_WIN_S * bm.FPS * UPSAMPLE))
        self.beats.accent(since * UPSAMPLE, gain, win)
        if pulse:  # and the pulse's tempo, with a beat on this note
            tfps = bm.FPS * UPSAMPLE
            self.beats.accent(since * UPSAMPLE, PULSE_GAIN, win, pulse * tfps, PULSE_TEMPO_TOL)
        if regular:
            self.regular_notes.append(t)
        if self.streak >= ACCENT_STREAK and len(self.onsets) >= 2 and ivl > 0:
            short = self.onsets[-2][0]  # the onset before this long note's
            if t - short <= SHORT_BEFORE * ivl:
                ago = f - int(round(short * bm.FPS))
                self.beats.accent(ago * UPSAMPLE, 1.0 / SHORT_PENALTY, win)

    def _meter_after(self, long_after: int) -> int:
        """The frames after the last onset, with no other, that make it a long note for the
        metre (:meth:`_meter`): ``long_after``, those of :meth:`_long_after`, and never fewer
        than ``METER_AFTER_SHARE`` of the interval before it: a note much shorter than the one
        before it is no accent of the metre's, whatever its length (module docstring)."""
        if len(self.onsets) < 2:
            return long_after
        before = self.onsets[-1][0] - self.onsets[-2][0]
        return max(long_after, math.ceil(METER_AFTER_SHARE * before * bm.FPS - 1e-9))

    def _meter(self, t: float, since: int) -> None:
        """A compound meter's beat, from the long notes (module docstring): where most onsets have a
        pitch (``METER_VOICED`` of the last ``VOICED_RECENT``) and of the last ``METER_NOTES`` long
        notes for the metre (:meth:`_meter_after`; this one, ``since`` frames ago, at ``t`` s, the
        last) fewer than ``METER_ON_BEATS`` lie on the tracker's predicted beats (within
        ``METER_BEAT_TOL_S``), while every gap between them is a whole number of one pulse's beats
        (the first gap, shortest first, in the tempo range that divides them all to within
        ``METER_TOL_S``), and that pulse is 3 : 2 or 2 : 3 to the tracker's beat (``METER_RATIOS``,
        to ``METER_RATIO_TOL``), ``METER_SHARE`` of the posterior is moved to the pulse's tempo with
        a beat at this note (:meth:`TwoTempoBeats.reseed`), and the network is unheard
        (:meth:`_observation`) for ``METER_HOLD_S``: longer than ``TEMPO_HOLD_AFTER_S``, so that
        when it is heard again the pulse's tempo is held (the held tempo's damping keeps the
        network's two eighths away) and it sets the phase. From then on, until a silence, far
        tempi are damped by ``METER_DAMP`` (:meth:`TwoTempoBeats.damping`)."""
        import numpy as np

        notes = list(self.meter_notes)[-METER_NOTES:]  # this one, at t, the last
        if len(notes) < METER_NOTES or self.bpm <= 0 or self.lost or self.resting:
            return
        pred = self.predicted[-64:]
        if self._voiced() < METER_VOICED or len(pred) < 4:
            return
        ivl = 60.0 / self.bpm
        beats = np.asarray(pred)

        def on_beat(x: float) -> bool:
            return bool(np.min(np.abs(beats - x)) <= METER_BEAT_TOL_S)

        if sum(on_beat(x) for x in notes) > METER_ON_BEATS * len(notes):
            return
        gaps = np.diff(np.asarray(notes))
        for g in sorted(gaps):
            if not 60.0 / bm.MAX_BPM <= g <= 60.0 / bm.MIN_BPM:
                continue
            n = np.maximum(1, np.round(gaps / g))
            if not np.all(np.abs(gaps - n * g) <= METER_TOL_S):
                continue
            pulse = float(np.sum(gaps) / np.sum(n))
            if self.tempo is not None and abs(math.log(60.0 / pulse / self.tempo)) > math.log(
                TEMPO_GIVEN_BAND
            ):
                return  # a pulse at a level the tempo given rules out
            if any(abs(pulse / ivl / k - 1) <= METER_RATIO_TOL for k in METER_RATIOS):
                tfps = bm.FPS * UPSAMPLE
                win = int(round(ACCENT_WIN_S * tfps))
                share = METER_SHARE
                self.beats.reseed(pulse * tfps, PULSE_TEMPO_TOL, since * UPSAMPLE, win, share)
                self.compound = (pulse, t + METER_HOLD_S)
                self.beats.damping(METER_DAMP)
                self._say("meter", t, bpm=round(60.0 / pulse, 2))
            return

    def _long_after(self) -> int:
        """The frames after the last onset, with no other, that make it a long note:
        ``LONG_NOTE_S``, or ``LONG_RATIO`` times the interval before it where that is sooner
        (never under ``LONG_MIN_S``), where at least ``VOICED_SHARE`` of the last
        ``VOICED_RECENT`` onsets had a pitch: a melody's note longer than the one before it
        (module docstring). Where few had one (dense polyphony), the intervals between onsets
        interleave the voices, and one longer than the one before says nothing."""
        need = LONG_NOTE_S
        if not self._one_line():
            return int(round(need * bm.FPS))
        before = self.onsets[-1][0] - self.onsets[-2][0]
        frames = int(round(min(need, max(LONG_MIN_S, LONG_RATIO * before)) * bm.FPS))
        b = int(round(before * bm.FPS))
        if not self._prev_long and abs(b - frames) <= LONG_SAME_FRAMES:
            # as long as the note before, to a frame, at the threshold: long only if that was
            # (each onset is known to a frame, and equal notes there were long every other)
            frames = max(frames, b + LONG_SAME_FRAMES + 1)
        return frames

    def _pitch(self, f: int, t: float) -> None:
        """The pitch of the last onset: the median of its first three frames with a clear YIN
        pitch within ``PITCH_FRAMES`` of it (of those there are, at the end of that time); a
        note's attack often has none yet, and its first voiced frame may still slide. Where one
        line is heard in the frames alone and its last note may still ring (:meth:`_ringing`),
        each frame is heard with that note cancelled (:meth:`BeatStream.pitch_under`), and the
        pitch left, where one is clear, is the frame's: the note before ringing under the next
        (a hall's reverberation, a piano's sustain) hides it from YIN, or makes YIN hear their
        common undertone (module docstring)."""
        if self._pending is None or f >= len(self.stream.pitch):
            return
        t_on, until, voiced = self._pending
        hz = self.stream.pitch[f]
        self._pending_own |= hz > 0
        ringing = self._ringing(t_on)
        under = self.stream.pitch_under(f, ringing) if ringing else 0.0
        hz = under if under > 0 else hz  # the note before cancelled, where it leaves one
        if hz > 0:
            voiced.append(69 + 12 * math.log2(hz / 440.0))
        if len(voiced) >= PITCH_VOICED or (f >= until and voiced):
            midi = sorted(voiced)[len(voiced) // 2]
            self.melody.append((t_on, midi))
            self._melody_t.append(t_on)
            if self._pending_own:
                self._own_t.append(t_on)
            self._say("pitch", t_on, pitch=round(midi, 2), known=round(t, 6))
            self._pending = None
        elif f >= until:
            self._pending = None

    def _say_level(self, t: float) -> None:
        """Log the input's level over the last second (``level``: its loudest frame, ``peak_db``;
        the level the analysis takes, ``level_db``, :meth:`BeatStream._gain`; with
        :attr:`auto_gain`, the ``gain_db`` it is heard with), for a level meter and a log's
        reader: a quiet input is the first thing to rule out where the robot misses the music."""
        st = self.stream
        extra = {"peak_db": round(20 * math.log10(max(self._level_peak, 1e-6)), 1)}
        if st.last_level_db is not None:
            extra["level_db"] = round(st.last_level_db, 1)
        if self.auto_gain and st.gain_db is not None:
            extra["gain_db"] = round(st.gain_db, 1)
        self._level_peak = 0.0
        self._say("level", t, **extra)

    def height(self, t: float) -> float | None:
        """The melody's height, -1 (its lowest of the last 8 s) .. 1 (its highest): the pitch of
        the latest onset with one; ``None`` while none has a pitch."""
        recent = [p for _at, p in self.melody[_bisect_left(self._melody_t, t - PITCH_RANGE_S) :]]
        if not recent:
            return None
        lo, hi = min(recent), max(recent)
        return 0.0 if hi - lo < 1.0 else 2 * (recent[-1] - lo) / (hi - lo) - 1

    def _watch(self, f: int, t: float, send=None) -> None:
        rms = self.stream.rms[f] if f < len(self.stream.rms) else 1e-12
        self.loudest = max(self.loudest, rms)
        self._level_peak = max(self._level_peak, rms)
        if (f + 1) % LEVEL_SAY_FRAMES == 0:
            self._say_level(t)
        fps = bm.FPS
        quiet = self.stream.rms[-int(REST_S * fps) :]
        silent = len(quiet) >= int(REST_S * fps) and _silent(max(quiet))
        if silent and not self.resting:
            self.resting = True
            self._rest(t, send)
            if not self._tapping(t):  # the next song starts free, but for a count-in begun
                self.beats.restart()
            if self.lost:  # nor is its beat lost: the robot rests, and the next song is heard
                self.lost, self.lost_why = False, ""  # afresh
                self.lost_events.append((t, "rest"))
            self.pulses.clear()
            self.short_pulses.clear()
            self.beats_heard.clear()
            if self.compound is not None:  # the next song starts free: no metre kept
                self.compound = None
                self.beats.damping(TEMPO_DAMP)
            # nor a tempo tapped, but in this silence (a count-in): the one given at the start
            if self.tempo != self.given and self.tapped_at < t - REST_S:
                self._give(self.given)
        elif not silent and self.resting and not _silent(rms):
            self.resting = False
            self.awaiting = None
            self.breath_from = None
            self.heard_since = t - LATENCY_S  # the music's first frame since the silence
            self._say("listening", t)
        elif self.awaiting is not None and self.resting and t >= self.awaiting:
            self.awaiting = None  # counted in, moved on the downbeat, and no music came
            self._rest(t, send)
        taken = self.beats_heard[-LOST_BEATS:]
        weak = len(taken) == LOST_BEATS and max(a for _, a in taken) < LOST_ACT
        if weak and not self.lost and not self._tapping(t):
            self._lose(t, "quiet", "the beat is lost: no move on a beat until it is heard again")
        elif (
            self.lost
            and self.lost_why == "quiet"
            and len(self.acts) > self.lost_at
            and max(self.acts[max(self.lost_at, len(self.acts) - fps) :]) >= 2 * LOST_ACT
        ):
            self._find(t)  # a beat heard since it was lost (not the frames before: lost and
            # found at once)

    def _tapping(self, t: float) -> bool:
        """Whether an operator is tapping along: a tap that set the tempo less than
        ``TAP_SERIES_GAP_S`` ago; the beat is then not lost (module docstring)."""
        return t - self.tapped_at < TAP_SERIES_GAP_S

    def _lose(self, t: float, why: str, message: str, **extra) -> None:
        self.lost, self.lost_why = True, why
        self.lost_at = len(self.acts)  # the first frame heard after it was lost
        self.lost_events.append((t, "beat_lost"))
        self._say("beat_lost", t, reason=why, message=message, **extra)

    def _find(self, t: float) -> None:
        self.lost, self.lost_why = False, ""
        self.lost_events.append((t, "beat_found"))
        self.beats_heard.clear()
        extra = {} if self.salience is None else {"salience": round(self.salience, 2)}
        if self.pulse is not None:
            extra["pulse"] = round(self.pulse, 2)
        self._say("beat_found", t, **extra)

    def _clarity(self, f: int, t: float) -> None:
        """The salience of the last ``CLEAR_BEATS`` predicted beats whose frames have been
        heard (at least two frames ago): the activation's largest within a frame of each, their
        mean, over the activation's mean since the first of them (1.0: no more at the beats
        than anywhere). Loses the beat under ``UNCLEAR_BELOW``, finds it over ``CLEAR_ABOVE``
        (module docstring); needs half of those beats heard. The beats predicted in a silence
        (a count-in's) say nothing of the music: only those since it was heard again count
        (with a count-in's beats counted, the robot danced the rag's first bars and then lost
        the beat "not clear" for 7 s)."""
        fps = bm.FPS
        since = self.heard_since * fps  # a silence's beats say nothing of the music's
        past = [
            b for b in self.predicted[-CLEAR_BEATS:] if since <= b * fps + 1 and b * fps + 2 < f
        ]
        if len(past) < CLEAR_BEATS // 2:
            return
        acts = self.acts
        flux = self.stream.flux  # the same frames' spectral flux: do onsets mark the beats?
        f0 = int(past[0] * fps)
        top = max(acts[f0:f], default=0.0)
        peaks, marked = [], []
        for b in past:
            k = int(round(b * fps))
            peak = max(acts[max(0, k - 1) : k + 2], default=0.0)
            if any(abs(b - r) <= ACCENT_TOL_S for r in self.regular_notes):
                peak = top  # a beat on a regular long note is heard, whatever the network says
            peaks.append(peak)
            marked.append(max(flux[max(0, k - 1) : k + 2], default=0.0))
        mean = sum(acts[f0:f]) / max(1, f - f0)
        self.salience = (sum(peaks) / len(peaks)) / (mean + 1e-6)
        level = sum(flux[f0:f]) / max(1, f - f0)
        self.onset_salience = (sum(marked) / len(marked)) / level if level > 0 else None
        beat = sorted(b - a for a, b in zip(past, past[1:], strict=False))[len(past) // 2 - 1]
        r = self._periodicity(f, beat * fps)
        if r is not None:
            self.pulses.append(r)
        full = len(self.pulses) == PULSE_BEATS
        self.pulse = sum(self.pulses) / len(self.pulses) if full else None
        # where no pitched music has been heard for the short window (the song has ended in
        # applause, or it is drums alone), the pulse is taken over that window only: a 6 s one
        # still holds the song's pulse for seconds after it ends (module docstring)
        short = None
        untonal = self._untonal(f, int(PULSE_SHORT_S * fps))
        if untonal:
            r = self._periodicity(f, beat * fps, PULSE_SHORT_S)
            if r is not None:
                self.short_pulses.append(r)
            if len(self.short_pulses) == PULSE_SHORT_BEATS:
                short = sum(self.short_pulses) / PULSE_SHORT_BEATS
        else:
            self.short_pulses.clear()
        if not self.lost and not self._tapping(t):
            if self.salience < UNCLEAR_BELOW:
                self._lose(
                    t,
                    "unclear",
                    "the beat is not clear in the music: the robot sways until it is",
                    salience=round(self.salience, 2),
                )
            elif (self.pulse is not None and self.pulse < PULSE_LOST) or (
                short is not None and short < PULSE_SHORT_LOST
            ):
                self._lose(
                    t,
                    "unclear",
                    "no steady pulse in the sound (applause, a crowd): the robot sways until "
                    "there is one",
                    pulse=round(
                        short if short is not None and short < PULSE_SHORT_LOST else self.pulse, 2
                    ),
                )
        elif (
            self.lost
            and self.lost_why == "unclear"
            and self.salience >= CLEAR_ABOVE
            and (self.onset_salience is None or self.onset_salience >= ONSETS_CLEAR)
            and (self.pulse is None or min(self.pulses) >= PULSE_FOUND)
            and (not untonal or (short is not None and short >= PULSE_SHORT_LOST))
        ):
            self._find(t)

    def _untonal(self, f: int, frames: int) -> bool:
        """Whether no pitched music was heard in the last ``frames`` frames: the median of the
        lasting peaks' share of the power (:meth:`BeatStream._tonality`) over each second's
        frames to any of them under ``TONAL_BELOW``."""
        import numpy as np

        a = f + 1 - frames - TONAL_FRAMES
        if a < 0:
            return False
        tonal = np.asarray(self.stream.tonal[a : f + 1], np.float64)
        if len(tonal) < frames + TONAL_FRAMES:
            return False
        win = np.lib.stride_tricks.sliding_window_view(tonal, TONAL_FRAMES)
        return float(np.median(win, axis=1).max()) < TONAL_BELOW

    def _periodicity(self, f: int, interval: float, window: float = PULSE_WINDOW_S) -> float | None:
        """How periodic the onsets heard are at the tracked beat: the spectral flux's
        autocorrelation over the last ``PULSE_WINDOW_S``, its mean taken out and normalised by
        its variance (1: the same every beat, 0: no relation), at the beat's interval
        ``interval`` (frames) and at twice it (a bar of two, where the beats themselves are
        syncopated), each the largest within ``PULSE_LAGS`` frames (a tempo that moves); the
        larger of the two. ``None`` until the window holds two intervals and more."""
        import numpy as np

        n = int(window * bm.FPS)
        x = np.asarray(self.stream.flux[max(0, f - n) : f], np.float64)
        if len(x) < 2 * interval + PULSE_LAGS + 2:
            return None
        x -= x.mean()
        var = float(x @ x) / len(x)
        if var <= 0.0:
            return None
        best = -1.0
        for lag in (interval, 2 * interval):
            for k in range(int(round(lag)) - PULSE_LAGS, int(round(lag)) + PULSE_LAGS + 1):
                if 0 < k < len(x):
                    best = max(best, float(x[:-k] @ x[k:]) / (len(x) - k) / var)
        return best

    def _sway(self, f: int, t: float, send) -> None:
        """While the beat is lost and the music plays: to one side and then the other, slowly
        (taking most of ``SWAY_S``), by ``SWAY_SHARE`` of the loudness's displacement; a move
        with no beat to land on (logged as ``sway``, not as a command on a beat)."""
        if t < max(self.wire_free, self.last_land):
            return  # the next frame tries again (the move on its way lands first)
        amp = SWAY_SHARE * self._displacement(f, bm.FPS)
        side = 1 if self.sways % 2 == 0 else -1
        targets, speeds = {}, {}
        for j in self.joints:
            sign = {"both": side, "negative": -1.0, "positive": 1.0}.get(j.directions, side)
            reach = 1.0 if j.directions == "both" else (0.5 + 0.5 * side)
            v = j.clamp(j.home + sign * amp * reach)
            targets[j.name] = v
            travel = abs(v - self.pose[j.name])
            speeds[j.name] = min(j.max_speed_dps, max(1.0, travel / (0.8 * SWAY_S)))
        self._glide(t, targets, speeds, send, "sway")
        self.sways += 1
        self.last_sway = t

    def _glide(self, t: float, targets, speeds, send, kind: str) -> None:
        """A move with no beat to land on (a sway, a breath), at ``speeds``, sent at ``t``
        (``send``, or written at once) and logged as ``kind``."""
        self._out(t, targets, speeds, send)
        self.pose.update(targets)
        self._say(kind, t, targets={k: round(v, 3) for k, v in targets.items()})

    def _out(self, at: float, targets, speeds, send) -> list[bytes]:
        """A command to ``targets`` (at ``speeds``, or the limits) leaving at ``at``: through
        ``send`` (queued for its time), or written at once; the wire busy for its transmit
        time. Returns its frames' bytes (one frame where the controller takes speeds). On a
        controller without speed commands (the ASC16, the RCB-1) the move is a ramp of frames
        along its trapezoid from the current pose, as ``play`` sends a show's
        (:func:`melomotion.motion.commanded.move_ramp`), each frame sent at its time, the wire
        busy until the last has gone. Until December 2026 it was one frame: a step of up to 44
        degrees that the servo ran at its own speed, whatever the robot file's limit."""
        from ..drivers.base import Command
        from ..motion.commanded import move_ramp

        if self.caps.speed:
            frames = [(at, targets, speeds)]
            self.wire_free = at + self.tx
        else:
            ramp = move_ramp(
                self.robot,
                self.caps,
                self.pose,
                targets,
                at + self._arrive(targets),
                speeds,
                wire_free=at,
            )
            frames = [(sp.send_t, sp.targets, None) for sp in ramp]
            self.wire_free = ramp[-1].send_t + self.caps.tx(list(ramp[-1].targets))
        out = []
        for t, tg, sp in frames:
            data = self.driver.prepare(Command(t, tg, sp))
            if send is not None:
                send(t, data)
            else:
                self.driver.write(data, t)
            out.append(data)
        return out

    def _displacement(self, f: int, frames: int) -> float:
        """Degrees of displacement for the loudness of the last ``frames`` frames against the
        loudest heard: ``MIN_AMPLITUDE`` of ``amplitude`` at silence, all of it at the loudest."""
        seg = self.stream.rms[max(0, f - frames) : f + 1] or [1e-12]
        level = min(1.0, max(seg) / self.loudest) if self.loudest > 0 else 0.0
        return self.amplitude * (MIN_AMPLITUDE + (1 - MIN_AMPLITUDE) * level)

    def _targets(self, f: int, least: float = 0.0) -> dict[str, float]:
        """The next move on a beat: to this side or the other (:attr:`count`), by the loudness's
        displacement (at least ``least`` of :attr:`amplitude`) and the melody's height."""
        amp = max(self._displacement(f, bm.FPS // 2), least * self.amplitude)
        side = 1 if self.count % 2 == 0 else -1
        h = self.height(f / bm.FPS)
        # the up-and-down joints reach out less on a low note (the expressive preset's contour
        # rule: high notes high); with no pitch heard, as far as the loudness says
        reach = 1.0 if h is None else 0.7 + 0.3 * h
        out = {}
        for j in self.joints:
            if j.directions == "both":
                v = j.home + side * amp
            elif j.directions == "negative":
                v = j.home - amp * (reach if side > 0 else 0.35)
            else:
                v = j.home + amp * (reach if side > 0 else 0.35)
            out[j.name] = j.clamp(v)
        return out

    def _shortened(self, targets, time: float) -> tuple[dict[str, float], float] | None:
        """``targets`` moved towards the current pose so that the move's lead fits in ``time``
        (s), with the share of the way kept; ``None`` where even ``SHORTEN_MIN`` of the way
        would not fit (or there is no travel). A move's time grows with its distance but not in
        proportion to it (its trapezoid's acceleration), so the share is found by bisection.
        Each joint stays between where it is and its target: within its limits."""
        if self._lead(targets) <= self._arrive(targets) or time <= self._arrive(targets):
            return None  # no travel, or not even the wire's time left

        def part(share):
            return {n: self.pose[n] + share * (v - self.pose[n]) for n, v in targets.items()}

        if self._lead(part(SHORTEN_MIN)) > time:
            return None
        lo, hi = SHORTEN_MIN, 1.0  # lo fits, hi does not
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if self._lead(part(mid)) <= time else (lo, mid)
        return part(lo), lo

    def _arrive(self, targets, speeds=None) -> float:
        """From a command to ``targets`` (at ``speeds``, or the limits) leaving until it takes
        effect: its bytes' expected transmit time
        (:meth:`melomotion.motion.commanded.Capabilities.tx_expected`, the frame's own encoding;
        ``self.tx``, the wire's budget, is an upper bound of it) and the latency."""
        return self.caps.tx_expected(targets, speeds=speeds) + self.latency

    def _lead(self, targets) -> float:
        """How long before its beat a move to ``targets`` leaves: the servos' travel from the
        current pose as the plan times a move on this controller
        (:func:`melomotion.motion.commanded.move_travel`: each joint's trapezoid, acceleration
        included), the wire's time and the latency."""
        from ..motion.commanded import move_travel

        return move_travel(self.robot, self.caps, self.pose, targets) + self._arrive(targets)

    def _judge_lead(self, targets) -> float:
        """The lead as it was timed until December 2026 (each joint at its speed limit, no
        acceleration, plus the wire's time and the latency): the moment a beat is judged
        (:meth:`_judge`), as the listener's tuning was made on."""
        travel = max(
            abs(v - self.pose[n]) / self.robot.joint(n).max_speed_dps for n, v in targets.items()
        )
        return travel + self.tx + self.latency

    def _commit(
        self, beat: float, at: float, targets, send, passed: int = 0, shortened: float = 1.0
    ) -> None:
        frames = self._out(at, targets, None, send)
        data = b"".join(frames)
        land = at + self._lead(targets)  # the lead from where the servos were
        self.last_land = land
        self.pose.update(targets)
        self.count += 1
        self.last_beat = beat
        self.sent.append(LiveCommand(beat, at, land, dict(targets), data))
        self._say("beat", beat, bpm=round(self.bpm, 2), moved=True, known=round(at, 6))
        self._say(
            "command",
            at,
            beat=round(beat, 6),
            land=round(land, 6),
            targets={k: round(v, 3) for k, v in targets.items()},
            bytes=len(data),
            **({"frames": len(frames)} if len(frames) > 1 else {}),  # a ramp's
            **({"passed": passed} if passed else {}),
            **({"shortened": round(shortened, 3)} if shortened < 1.0 else {}),
        )

    def _downbeat(self, f: int, t: float, send) -> None:
        """Counted in (:attr:`count_in`): the move on the beat after the count, sent by its lead so
        that it lands as the music comes in, at least ``COUNT_IN_SHARE`` of the amplitude (how
        loud the music comes in is not yet heard); never late: where it can no longer land on
        that beat it is not made. The music not heard by a beat after it, the robot goes home."""
        beat, interval = self.downbeat
        if len(self.sent) and abs(beat - self.sent[-1].beat) < 0.5 * interval:
            self.downbeat = None  # moved on already, as on any beat
            return
        targets = self._targets(f, COUNT_IN_SHARE)
        lead = self._lead(targets)
        if beat - lead > t + self._next:
            return  # not due yet
        self.downbeat = None
        if beat - lead < max(t, self.wire_free, self.last_land) - 1.0 / bm.FPS:
            self._say("count_in", t, missed=round(beat, 6), message="too late to land on it")
            return
        self._commit(beat, max(beat - lead, t), targets, send)
        # judged now, as a predicted beat as any: its salience is measured
        self.predicted.append(beat)
        self._taken(beat)
        self.last_judged = beat
        self.awaiting = beat + interval

    def _rest(self, t: float, send=None) -> None:
        """Home, slowly (a quarter of each joint's speed limit): sent once the move on its way
        has landed and the wire is free (``send``, or written then), so a silence never cuts a
        move short (a move leaves by the servos' whole lead, acceleration included, so one is
        often still on its way when the silence is heard)."""
        home = {j.name: j.home for j in self.joints}
        slow = {j.name: j.max_speed_dps * 0.25 for j in self.joints}
        travel = max(abs(self.pose[n] - v) / slow[n] for n, v in home.items())
        at = max(t, self.wire_free, self.last_land)
        arrive = self._arrive(home, slow)  # before it is sent: the speeds it tells are new
        self._out(at, home, slow, send)
        self.rest_until = at + arrive + travel  # on a ramp controller too
        self.pose.update(home)
        self.breath_from = None
        self._say("rest", t, message="silence: the robot rests at home")

    def _breathe(self, t: float, send) -> None:
        """At rest (:attr:`idle` ``"breathing"``): the head and base joints (or the first one
        danced) breathe around home as the offline modes' idle breathing does
        (:func:`melomotion.motion.ambient.breathing_offset`: a 0.25 Hz swell and Perlin noise, 3 %
        of each joint's range, clear of its limits), from ``BREATH_AFTER_S`` after the slow way
        home has landed until the music is heard again: every ``BREATH_PERIOD_S`` a command
        to where the breath will be one period on, at the speed that gets it there in that
        period (logged as ``breath``)."""
        from ..motion import ambient

        if t < self.rest_until + BREATH_AFTER_S or t < self.wire_free:
            return
        if self.breath_from is not None and t - self._last_breath < BREATH_PERIOD_S:
            return
        if self.breath_from is None:
            self.breath_from = t
        if self._noise is None:
            self._noise = ambient.Perlin1D(0)
        ahead = t + BREATH_PERIOD_S - self.breath_from
        targets, speeds = {}, {}
        for j in self.breathers:
            targets[j.name] = ambient.breath(j, j.home, ahead, self._noise)
            travel = abs(targets[j.name] - self.pose[j.name])
            speeds[j.name] = min(j.max_speed_dps, max(0.5, travel / BREATH_PERIOD_S))
        self._glide(t, targets, speeds, send, "breath")
        self._last_breath = t
        self.breaths += 1


def read_clip(path, channel: int | None = None) -> tuple:
    """A recording as mono float32 at 22,050 Hz (the analyzers' reader): its channels mixed, or
    only ``channel`` (from 1)."""
    from ..music.audio import read_audio

    y, sr, _info = read_audio(path, bm.SR, channel=channel)
    return y, sr


def _write_due(queue: list, driver, due_at) -> None:
    """Write the ``(input clock s, bytes)`` commands of ``queue`` whose moment has come, in
    order: ``due_at(at)``, that moment on ``time.monotonic()``'s clock (``None``: at once)."""
    import time

    while queue:
        at, data = queue[0]
        if due_at is not None and time.monotonic() < due_at(at) - 0.002:
            return
        queue.pop(0)
        driver.write(data, at)


class _Taps:
    """An operator's taps for :meth:`LiveDance.tap`: ``source`` a queue (``queue.Queue`` or
    ``SimpleQueue``) into which another thread puts ``time.monotonic()`` at each tap, or a list of
    taps already on the input clock (s: scripted, as :func:`listen_file` at any pace). Each is
    given once the input has been heard past it."""

    def __init__(self, source):
        self.queue = None if isinstance(source, (list, tuple)) else source
        self.pending: list[float] = [] if self.queue is not None else sorted(map(float, source))

    def give(self, dance, now: float, clock=None) -> None:
        """Tap ``dance`` with the taps its frames have been heard past, the input having come
        to ``now`` (s, input clock); ``clock(m)``: a monotonic time on the input clock (queued
        taps; ``None``: each at ``now``)."""
        import queue as queues

        while self.queue is not None:
            try:
                m = self.queue.get_nowait()
            except queues.Empty:
                break
            self.pending.append(clock(m) if clock is not None else now)
        while self.pending and self.pending[0] <= dance.heard_s:
            dance.tap(self.pending.pop(0))


def _dance(driver, log, **options) -> LiveDance:
    """The :class:`LiveDance` a listening drives ``driver`` with (``options``: its fields)."""
    return LiveDance(driver.robot, driver, log=log, **options)


def listen_file(
    path,
    driver,
    *,
    log=None,
    pace: float = 1.0,
    block: int = 220,
    stop=None,
    channel=None,
    tempo: float | None = None,
    taps=None,
    count_in: int = 0,
    idle: str = "none",
    auto_gain: bool = False,
):
    """Stream a recording through the live path (:class:`LiveDance`) at ``pace`` x real time
    (``0``: as fast as it computes, on the clip's own clock); returns the :class:`LiveDance`.
    ``channel`` (from 1): hear only that channel of the recording (default: all, mixed).
    ``tempo``: the music's tempo, roughly (bpm: :attr:`LiveDance.tempo`). ``taps``: an
    operator's taps (:meth:`LiveDance.tap`), a queue of ``time.monotonic()`` times (put by
    another thread as they come; at pace 0, each is taken as the clip's time it arrives at) or
    a list of times on the clip's clock (s). ``count_in``: the beats an operator counts in
    (:attr:`LiveDance.count_in`); ``idle``: at rest, still or breathing (:attr:`LiveDance.idle`);
    ``auto_gain``: heard at one level whatever the clip's (:attr:`LiveDance.auto_gain`).

    At real-time pace each command leaves at its time on the wall clock (the input clock is the
    clip's sample clock, started when the first block is taken in); faster, the commands are
    written as they are decided and their times are the clip clock's.
    """
    import time

    y, sr = read_clip(path, channel)
    dance = _dance(driver, log, tempo=tempo, count_in=count_in, idle=idle, auto_gain=auto_gain)
    t0 = time.monotonic()  # the clip's sample 0 is taken in now: the log's zero
    if log is not None:
        log.zero(t0)
    queue: list[tuple[float, bytes]] = []
    tapped = None if taps is None else _Taps(taps)

    def send(at, data):
        queue.append((at, data))

    for a in range(0, len(y), block):
        if stop is not None and stop.is_set():
            break
        now = min(len(y), a + block) / sr
        if pace > 0:
            wait = t0 + now / pace - time.monotonic()
            if wait > 0:
                time.sleep(wait)
        dance.feed(y[a : a + block], now, send)
        if tapped is not None:
            tapped.give(dance, now, (lambda m: (m - t0) * pace) if pace > 0 else None)
        # every command waits for its moment on the input clock
        _write_due(queue, driver, (lambda at: t0 + at / pace) if pace > 0 else None)
    for at, data in queue:  # the clip has ended: the last moves at their times; STOP wins
        if stop is not None and stop.is_set():
            break
        wait = t0 + at / pace - time.monotonic() if pace > 0 else 0.0
        if wait > 0 and (stop.wait(wait) if stop is not None else time.sleep(wait)):
            break
        driver.write(data, at)
    return dance


def check_tempo(tempo) -> float:
    """A tempo given (bpm, a number from the command line or a studio request) the tracker can
    dance to, as a float: within its range (``MIN_BPM`` to ``MAX_BPM`` of the beat model), or an
    :class:`~melomotion.errors.InputError`."""
    from ..errors import InputError

    if isinstance(tempo, bool) or not isinstance(tempo, (int, float)):
        raise InputError(None, f"tempo is beats a minute, a number, not {tempo!r:.60}")
    tempo = float(tempo)
    if not (math.isfinite(tempo) and bm.MIN_BPM <= tempo <= bm.MAX_BPM):
        raise InputError(
            None, f"--tempo {tempo:g}: give the beat's tempo, {bm.MIN_BPM:g} to {bm.MAX_BPM:g} bpm"
        )
    return tempo


def check_idle(idle) -> str:
    """What the robot does at rest in a silence (:attr:`LiveDance.idle`, ``listen --idle``):
    one of ``IDLE``; or an :class:`~melomotion.errors.InputError`."""
    from ..errors import InputError

    if idle not in IDLE:
        raise InputError(None, f"--idle is {' or '.join(IDLE)}, not {idle!r:.60}")
    return idle


def check_count_in(beats) -> int:
    """A count-in (:attr:`LiveDance.count_in`, ``listen --count-in``): the beats an operator taps
    in a silence before the music comes in on the next, ``0`` (none) or 2 to ``COUNT_IN_MAX``
    (the taps a series keeps), as an int; or an :class:`~melomotion.errors.InputError`."""
    from ..errors import InputError

    if isinstance(beats, bool) or not isinstance(beats, int):
        raise InputError(None, f"a count-in is a number of beats, not {beats!r:.60}")
    if beats != 0 and not 2 <= beats <= COUNT_IN_MAX:
        raise InputError(
            None, f"--count-in {beats}: give the beats counted in, 2 to {COUNT_IN_MAX} (0: none)"
        )
    return beats


def list_inputs() -> list[dict]:
    """This machine's sound-card inputs, as ``listen --device`` takes them: PortAudio's devices
    with an input channel, each ``{"index", "name", "channels", "rate", "host", "default"}``
    (``index`` and ``name`` are what ``--device`` takes; ``default``: the input used when none
    is named). Empty where there is none (a machine with no sound card); a one-line
    :class:`~melomotion.errors.InputError` where PortAudio cannot be loaded."""
    from ..errors import InputError

    try:
        import sounddevice as sd

        devices = list(sd.query_devices())
    except Exception as exc:  # noqa: BLE001 - no libportaudio2 (OSError), PortAudio's own
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(
            None, f"cannot list the audio inputs: {text} (on Debian: apt-get install libportaudio2)"
        ) from None
    try:
        hosts = [h["name"] for h in sd.query_hostapis()]
    except Exception:  # noqa: BLE001 - a host API list is a nicety
        hosts = []
    try:
        default = sd.query_devices(kind="input").get("index")
    except Exception:  # noqa: BLE001 - no default input (PortAudio says -1)
        default = None
    out = []
    for k, d in enumerate(devices):
        if int(d.get("max_input_channels", 0)) < 1:
            continue
        index = int(d.get("index", k))
        host = d.get("hostapi")
        out.append(
            {
                "index": index,
                "name": str(d.get("name", "")),
                "channels": int(d["max_input_channels"]),
                "rate": int(d.get("default_samplerate") or 0),
                "host": hosts[host] if isinstance(host, int) and 0 <= host < len(hosts) else "",
                "default": index == default,
            }
        )
    return out


def _inputs_said(most: int = 4) -> str:
    """The audio inputs there are, for an error's line: ``0 'USB Audio', 2 'Built-in'`` (the
    first ``most``), or that there is none."""
    try:
        found = list_inputs()
    except Exception:  # noqa: BLE001 - the error being said is the first one
        return "melomotion inputs lists the inputs"
    if not found:
        return "this machine has no audio input"
    names = ", ".join(f"{d['index']} {d['name']!r}" for d in found[:most])
    more = f" and {len(found) - most} more" if len(found) > most else ""
    return f"the inputs: {names}{more}; melomotion inputs lists them"


def check_input(device=None, channel: int = 1) -> tuple:
    """The sound-card input ``device`` (a name, a number, or ``None``: the default) and its
    ``channel`` (counted from 1), checked before anything listens: ``(device, channel, rate)``;
    a one-line :class:`~melomotion.errors.InputError` naming what is wrong."""
    from ..errors import InputError

    if isinstance(device, str):
        device = device.strip() or None  # blank: the default input
        if device is not None and len(device) > 200:
            raise InputError(None, "an audio input's name is at most 200 characters")
        if device is not None and device.isdigit():
            device = int(device)
    if isinstance(device, bool) or not (
        device is None or isinstance(device, str) or (isinstance(device, int) and device >= 0)
    ):
        raise InputError(None, f"an audio input is a name or a number, not {device!r:.60}")
    if isinstance(channel, bool) or not isinstance(channel, int) or channel < 1:
        raise InputError(None, f"an input channel is counted from 1, not {channel!r:.60}")
    try:
        import sounddevice as sd

        info = sd.query_devices(device, "input")
    except Exception as exc:  # noqa: BLE001 - PortAudio's own errors, one line
        text = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        raise InputError(None, f"no audio input {device!r}: {text} ({_inputs_said()})") from None
    channels = int(info["max_input_channels"])
    if not 1 <= channel <= channels:
        raise InputError(None, f"input {info['name']!r} has channels 1..{channels}, not {channel}")
    return device, channel, int(info["default_samplerate"])


def listen_device(
    driver,
    *,
    device=None,
    channel: int = 1,
    log=None,
    stop=None,
    seconds=None,
    tempo=None,
    taps=None,
    count_in: int = 0,
    idle: str = "none",
    auto_gain: bool = False,
):
    """Listen to a sound-card input (``sounddevice``; ``device`` by name or number, ``channel``
    counted from 1: :func:`check_input`) until ``stop`` is set or ``seconds`` pass; returns the
    :class:`LiveDance`. The input clock is the stream's sample count since the first block.

    The input clock is tied to the wall clock at each block: its last sample was captured as
    long before the block arrived as PortAudio says (``currentTime - inputBufferAdcTime``, or
    the stream's latency where the host gives no times), and of the last ``CLOCK_BLOCKS``
    blocks the earliest such tie is kept (a block that arrives late, not early, is the jitter),
    so the tie follows the sound card's clock with no drift. With it, a sample is heard on the
    music's clock, not when its block arrived: the dance knows each frame that much later
    (:attr:`LiveDance.input_delay`, the median of the last ``CLOCK_BLOCKS``), so that its moves
    still leave by their leads, and each command is written at its time on that clock, as
    :func:`listen_file` writes them, not when it was decided (up to a frame early). The log's
    zero is the capture of sample 0.

    Samples the sound card dropped (PortAudio's input overflow: the machine was too busy to take
    a block in time) would put the input clock behind the music for the rest of the show, every
    move late by as much; they are filled with silence, as many as the block's capture time
    says are missing, at most ``DROP_FILL_MAX_S``, and each gap is logged (``dropped``).
    ``tempo``: the music's tempo, roughly (bpm: :attr:`LiveDance.tempo`). ``taps``: a queue of
    an operator's taps, the ``time.monotonic()`` of each (:meth:`LiveDance.tap`), put on the
    input clock by the same tie: a tap is the moment the operator heard the beat. ``count_in``:
    the beats an operator counts in (:attr:`LiveDance.count_in`); ``idle``: at rest, still or
    breathing (:attr:`LiveDance.idle`); ``auto_gain``: heard at one level whatever the input's
    (:attr:`LiveDance.auto_gain`)."""
    import queue
    import time
    from collections import deque as ring

    import numpy as np
    import sounddevice as sd

    device, channel, rate = check_input(device, channel)
    blocks: queue.Queue = queue.Queue()
    latency = [0.0]  # the stream's, once open: where the host gives no capture times

    def callback(indata, frames, time_info, status):
        now = time.monotonic()
        adc = getattr(time_info, "inputBufferAdcTime", 0.0) or 0.0  # 0: the host cannot tell
        cur = getattr(time_info, "currentTime", 0.0) or 0.0
        # the first sample's age at the callback, and the stream's time of its capture
        age = cur - adc if adc > 0 and cur >= adc else latency[0] + frames / rate
        overflow = bool(getattr(status, "input_overflow", False))
        blocks.put((now, age, adc if adc > 0 else None, overflow, indata[:, channel - 1].copy()))

    dance = _dance(driver, log, tempo=tempo, count_in=count_in, idle=idle, auto_gain=auto_gain)
    heard = 0
    first = None  # the first block's (stream capture time, monotonic capture time)
    ties: ring = ring(maxlen=CLOCK_BLOCKS)  # monotonic time less input clock, per block
    delays: ring = ring(maxlen=CLOCK_BLOCKS)
    queued: list[tuple[float, bytes]] = []  # (input clock s, bytes) not yet due
    tapped = None if taps is None else _Taps(taps)

    def send(at, data):
        queued.append((at, data))

    def due() -> None:
        _write_due(queued, driver, lambda at: at + min(ties))

    t_end = None if seconds is None else time.monotonic() + seconds
    resample = None
    if rate != bm.SR:  # one stream, so the blocks' edges join with no click
        import soxr

        resample = soxr.ResampleStream(rate, bm.SR, 1, dtype="float32")
    # the stream opens the channels up to the one listened to; low latency: heard sooner. Its
    # latency is known once it is open, before it starts (the first block's callback)
    stream = sd.InputStream(
        device=device, channels=channel, samplerate=rate, callback=callback, latency="low"
    )
    latency[0] = float(getattr(stream, "latency", 0.0) or 0.0)
    with stream:
        while (stop is None or not stop.is_set()) and (t_end is None or time.monotonic() < t_end):
            wait = 0.1
            if queued and ties:
                wait = min(wait, max(0.0, queued[0][0] + min(ties) - time.monotonic()))
            try:
                arrived, age, adc, overflow, y = blocks.get(timeout=wait)
            except queue.Empty:
                if ties:
                    due()
                continue
            captured = arrived - age  # the block's first sample, on the monotonic clock
            if first is None:
                first = (adc, captured)
                if log is not None:
                    log.zero(captured)
            elif overflow:  # samples lost before this block: as many as its time says
                if adc is not None and first[0] is not None:
                    since = adc - first[0]
                else:
                    since = captured - first[1]
                gap = min(int(round(since * rate)) - heard, int(DROP_FILL_MAX_S * rate))
                if gap > 0:
                    dance.dropped_s += gap / rate
                    if log is not None:
                        ms = round(gap / rate * 1e3, 1)
                        log.write({"t": round(heard / rate, 6), "kind": "dropped", "ms": ms})
                    y = np.concatenate([np.zeros(gap, np.float32), y])
                    captured -= gap / rate
            ties.append(captured - heard / rate)
            heard += len(y)
            delays.append(time.monotonic() - (heard / rate + min(ties)))
            dance.input_delay = max(0.0, float(np.median(delays)))
            if resample is not None:
                y = resample.resample_chunk(np.asarray(y, np.float32))
            dance.feed(y, heard / rate, send)
            if tapped is not None:
                tapped.give(dance, heard / rate, lambda m: m - min(ties))
            due()
    # what is still queued is dropped: STOP (or the time asked for) has ended the listening
    return dance
