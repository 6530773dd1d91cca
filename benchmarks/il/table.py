"""The imitation-learning section of benchmarks/README.md, from benchmarks/results/il/*.json.

    uv run python -m benchmarks.il.table        (prints the section; `make bench` includes it)

One row per run of `benchmarks/il/run.py`; a fit check (eval on the training seeds) is labelled
as such, never as a result.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "results" / "il"
TARGETS = {"stack": 80, "pick-place": 80, "take-knife": 70}  # % success, issue 10


NOTES = """
#### Round 14 (2026-12-25, 15:17-16:53 UTC): the cube relative to the hand: Stack 84 of 100

Machine: the 2-core VM of round 13 (no GPU lent), with niced two-arm operator runs (and a
test run for 6 min) beside the whole training: lerobot-train ran at 1.7-2.4 steps/s, so this
run's 83 min of training is wall time on a shared CPU, not the recipe's cost alone (round 12
trained the same model the same 10000 steps in 58 min on its VM; this VM ran 2.3 steps/s
alone, i.e. 72 min).

- **The change** (round 13's lead: the policy's own first closes sat 12.5 mm beside cube A's
  centre, 2-4x the demos'): new `--object-relative` (`gym_oat.state`, the env keyword
  `object_relative`, the same in the training copy and at evaluation) appends every object's
  position minus the ee's to `observation.state` (for stack `cube_a-ee.x` ... `cube_b-ee.z`).
  ACT normalises each input by its spread over the demos (~10 cm for the cubes' and the ee's
  positions), so the few millimetres that decide a grasp were a small difference of two large
  normalised inputs; the offsets give them directly.
- **The same 100 demos as round 13** (its recording, kept in /work/il_reaim), the same recipe
  and steps (`uv run python -m benchmarks.il.run --work /work/il_reaim --name st100_objrel
  --task stack --source synthetic --demos 100 --success-hold 1 --collect-workers 2
  --policy-arg chunk_size=80 --steps 10000 --save-freq 2000 --eval-episodes 50 --eval-batch 10
  --object-relative`, then `--from-run st100_objrel --eval-seed 200000` and `--from-run
  st100_objrel:8000`): **84 % on seeds 100000-100049 and 84 % on 200000-200049 (84 of 100;
  round 13 without the offsets: 68 of 100), 78 % at 8000 steps** (round 13: 56 %), loss 0.175
  (0.183). Paired on the same seeds against round 13: 12 won / 3 lost (exact McNemar p 0.035),
  11 / 4 (p 0.12), and 17 / 6 at 8000 steps (p 0.035); over the 100 held-out episodes 23 / 7
  (p 0.005).
- **Stack's success target (>= 80 %) is met at 10000 steps; the "within 60 min of training"
  part is not shown on this VM**: 83 min here with other jobs beside, 72 min at this VM's
  quiet rate; the 8000-step checkpoint (67 min here, ~58 min at the quiet rate) makes 78 %.
  What makes OAT data learnable, in one line: give the policy the relation it must act on
  (the object relative to the hand) as an input of its own.

#### Round 13 (2026-12-25, 08:55-11:00 UTC): sharper demos, the same policy (Stack 68 of 100)

Machine: a new 2-core VM (no GPU lent), slower than round 12's: lerobot-train ran at 2.3
steps/s alone at its start (10000 steps = 72 min) and at 1.0-1.9 with operator benchmarks, a
test run and the evaluations beside it, so this run's 100 min of training is not the recipe's
cost; round 12 did the same 10000 steps in 58 min.

- **The question**: round 12's failures were half grasp precision, and the demos' own grasps
  spread 8.7 mm median (16.6 mm p90) across the cube, the operator's misjudgement. The operator
  model now judges an object against the gripper it sees near it and re-aims (issue 14's
  change, `collect/operators.py`): in the new recording the grasp centre at each demo's first
  close sits **2.9 mm median (5.3 mm p90) across** from cube A's centre (`uv run python -m
  benchmarks.il.inspect_demos /work/il_reaim/stack_synthetic_hold1_state_nohand`, new figure),
  and `collect` kept 100 of 116 attempts (round 12: 100 of 141).
- **The answer: no gain.** The same recipe (`uv run python -m benchmarks.il.run --work
  /work/il_reaim --name st100_reaim --task stack --source synthetic --demos 100 --success-hold
  1 --collect-workers 2 --policy-arg chunk_size=80 --steps 10000 --save-freq 2000
  --eval-episodes 50 --eval-batch 10`, then `--from-run st100_reaim --eval-seed 200000` and
  `--from-run st100_reaim:8000`): **66 % on seeds 100000-100049, 70 % on 200000-200049 (68 of
  100), 56 % at 8000 steps**, loss 0.183; round 12's demos gave 74 / 68 % (71 of 100) and 58 %.
  Paired on the same seeds: 6 won / 10 lost (p 0.45), 9 / 8 (p 1.0), 12 / 13 (p 1.0).
  Centring the demos' grasps by two thirds did not move the policy: the target (>= 80 %) is
  still not met, and the grasp offset of the demos is not what limits it.
- Where it fails (`uv run python -m benchmarks.il.failures /work/il_reaim/runs/st100_reaim
  --episodes 20 --n-action-steps 80`): 12 of 20 succeed; grasp 2 (closed 24-30 mm beside cube
  A), carry 3, place 2, and 1 placed but still holding. The policy's own grasps are the
  imprecise part: at its first close the tcp is 12.5 mm (median over the 20) beside cube A's
  centre, where the demos' first closes sit 2.9 mm across and 5.2 mm along (medians): the
  policy does not
  reproduce the demos' precision from the state, so cleaner demos alone do not lift it. What
  is left to try: the policy's side (a longer fit at a lower rate, a state that gives the cube
  relative to the hand), not the data's.

#### Round 12 (2026-12-24, 19:05-21:35 UTC): Stack 74 % within the hour (1 s tail, whole chunk)

Machine: the same 2-core VM (no GPU lent); niced operator benchmarks beside the first training,
two evaluations and a test run beside the second's last 25 min: train minutes are wall time on
the shared CPU.

- **Stack, 100 synthetic-operator demos ending 1 s into their success, the whole chunk of 80
  run, 10000 steps in 58 min: 74 % (37 of 50) on seeds 100000-100049, 68 % (34 of 50) on
  200000-200049** (71 of 100), loss 0.185 (`uv run python -m benchmarks.il.run --work /work/il
  --name st100_hold1 --task stack --source synthetic --demos 100 --success-hold 1
  --collect-workers 2 --policy-arg chunk_size=80 --steps 10000 --save-freq 2000
  --eval-episodes 50 --eval-batch 10`, then `--from-run st100_hold1 --eval-seed 200000`;
  `collect` kept 100 of 141 attempts in 230 s with 2 Ray workers). The previous best was 58 %
  after 94 min (round 10's `syn100_c80` at 12000 steps, the whole chunk, demos ending 1/3 s
  into success); on the same 50 seeds this run wins 13 and loses 5 (exact McNemar p 0.10).
  **The target (>= 80 % within 60 min) is still not met.** Its 8000-step checkpoint (47 min)
  made 58 % (`--from-run st100_hold1:8000`): the last 2000 steps were worth 16 points on these
  seeds, more than a 50-episode estimate's spread (+-7) alone.
- Where it fails (`uv run python -m benchmarks.il.failures /work/il/runs/st100_hold1 --episodes
  20 --n-action-steps 80`): 16 of 20 succeed; reach 1 and grasp 1 (the hand closed 33-34 mm
  beside cube A), carry 2 (A lifted, never over B). The grasp's precision is half of what is
  left; the demos' own grasps spread: at each demo's first close the wrist is 8.7 mm from
  cube A's centre across (median; 16.6 mm at p90; a one-off script over the recording), the
  operator's misjudged cube (6 mm per axis).
- **Cosine learning-rate decay** (new `--lr-schedule cosine`: LeRobot's
  `cosine_annealing_with_warmup` from the same 3e-4 to 0 over the run, 2 % warm-up), the same
  demos and steps (`--name st100_hold1_cos ... --lr-schedule cosine`): **68 % at 10000 steps
  (74 min of training, other jobs beside its last 25), 56 % at 8000** (`--from-run
  st100_hold1_cos:8000`), against the constant rate's 74 % and 58 %, loss 0.203 vs 0.185:
  no gain (10 / 7 and 10 / 9 discordant seeds, p 0.63 and 1.0). The recipe keeps LeRobot's
  constant ACT rate.
- **Correction to round 11**: the OAT data's higher loss is not frame-to-frame jitter. The
  residual of each wrist-position target about its centred 9-frame mean, as a share of that
  target's spread over the dataset (a one-off script over the four PickPlace recordings of
  round 11): synthetic operator 1.7 / 1.2 / 3.3 % (x / y / z), scripted expert 0.8 / 1.1 / 3.0 %,
  keyboard 3.6 / 1.4 / 2.0 %, SpaceMouse 0.4 / 0.2 / 0.5 %. What the OAT operator's demos carry
  that the expert's do not is slower: where it grasps (its misjudgement) and when.

#### Round 11 (2026-12-24, 16:01-18:35 UTC): who made the demos (deliverable 3)

Machine: this session's new 2-core VM (no GPU lent; ~3x faster per env step than round 10's),
sharing the CPU with other benchmarks (load 3-5): train minutes are not comparable across rows.
Each source's run: `uv run python -m benchmarks.il.run --work /work/il --name
pp100_hold1_<source> --task pick-place --source <source> --demos 100 --success-hold 1
--collect-workers 2 --policy-arg chunk_size=80 --policy-arg n_action_steps=40 --steps 4000
--eval-episodes 50 --eval-batch 10` (the synthetic row is its re-run on this VM and code, 78
%; round 9's `pp100_hold1`, the same command on the previous VM, gave 72 %: 11 / 8 discordant
seeds between the two, the run-to-run spread of one recipe). The table is above ("Who made the
demos") with its figure.

- **The scripted expert's demos teach best (98 %, p 0.002 against the synthetic operator's 78
  %); the keyboard's (88 %) and the SpaceMouse's (74 %) are not distinguishable from the OAT
  synthetic operator's on these 50 paired seeds** (9 / 4 and 8 / 10 discordant, p 0.27 and
  0.81).
- What differs in the data (`uv run python -m benchmarks.il.inspect_demos
  /work/il/pick-place_<source>_hold1_raw`): expert 24,037 frames (240 per demo, 46 % idle,
  close -> lift 27 frames); keyboard 44,986 (450 per demo, 13 % idle, close -> lift 41);
  SpaceMouse 48,373 (484 per demo, 0.8 % idle: the analog device is never quite still,
  close -> lift 41). At
  4000 x 64 samples the keyboard policy saw half the expert's epochs (5.7 vs 10.7) and still
  reached 88 %: demo length is not what costs the OAT data. The training loss: expert
  0.069, keyboard 0.081, SpaceMouse 0.127, OAT 0.222 (3x the keyboard's for a success not
  measurably lower): the OAT wrist targets carry frame-to-frame noise (detector jitter and the
  wrist estimate's depth error, which the operator's closed loop corrects only on average), the
  SpaceMouse's a person's continuous small corrections; the keyboard's discrete key steps and
  the expert's planned moves do not. Round 7's 9-frame smoothing of the wrist target did not
  help on Stack; a filter in the recorder that keeps the operator's intent but not the
  detector's jitter is the next lever for OAT data. (Corrected in round 12: the OAT targets'
  frame-to-frame residual is 1-3 % of their spread, as the expert's; not the lever.)

#### Round 10 (2026-12-24, 09:42-11:50 UTC): run the whole chunk: PickPlace 86 %, TakeKnife 86 %

Machine: the same 2-core VM (no GPU lent), nothing but this round's jobs; from 10:08 to 10:43
the evaluations below shared the CPU with the TakeKnife training (success rates do not depend
on the load; that training's 50 min are inflated by it: the same 4000 steps took 28 min alone
for PickPlace).

- **PickPlace trained on to 6000 steps (the 1 s-tail demos): 74 % (37 of 50)**, loss 0.205,
  44 min of training in all (`uv run python -m benchmarks.il.run --work /work/il-syn --task
  pick-place --source synthetic --demos 100 --success-hold 1 --resume pp100_hold1 --steps 6000
  --save-freq 2000 --name pp100_hold1_s6000 --eval-episodes 50 --eval-batch 10`, 09:42-10:01);
  72 % at 4000 steps: a plateau.
- **How many of a chunk's actions run before the policy re-plans** (`n_action_steps`, an
  inference setting only: ACT's loss does not read it). The recipe ran half of each chunk (20
  of 40, 40 of 80); LeRobot's own default runs all of it (100 of 100). The same checkpoints
  evaluated again, `uv run python -m benchmarks.il.run --work /work/il-syn --task T --source
  synthetic --demos 100 [--success-hold 1] --from-run RUN:STEP --eval-arg n_action_steps=N
  --name NAME --eval-episodes 50 --eval-batch 10 [--eval-seed 200000]`:

  | checkpoint | eval seeds | 20 of 80 run | 40 of 80 (as trained) | 60 of 80 | 80 of 80 |
  | --- | --- | ---: | ---: | ---: | ---: |
  | PickPlace `pp100_hold1`, 6000 steps (44 min) | 100000-100049 | 38 % | 74 % | 84 % | **86 %** |
  | the same | 200000-200049 (drawn after the row above) | | 80 % | 86 % | **94 %** |
  | TakeKnife `tk100`, 4000 steps | 100000-100049 | | 64 % | | **86 %** |
  | Stack `syn100_c80`, 6000 steps (45 min) | 100000-100049 | | 22 % | | 34 % |
  | Stack `syn100_c80`, 12000 steps (94 min) | 100000-100049 | | 38 % | 50 % | 58 % |

  Whole chunk vs half, paired on the same seeds (exact McNemar): PickPlace 90 vs 77 of 100
  (15 won, 2 lost, p 0.002), TakeKnife 43 vs 32 of 50 (13 won, 2 lost, p 0.007), Stack 46 vs
  30 of 100 over its two checkpoints (23 won, 7 lost, p 0.005); monotone in every row. The
  60 / 80 settings were tried after PickPlace's first row; the 200000 seeds, TakeKnife and
  Stack checked that choice on episodes it had not seen. **PickPlace >= 80 % and TakeKnife
  >= 70 % are met** (86 % each; PickPlace 94 % on the second seed set) with 44 and <= 50 min of
  training; **Stack is not** (34 % within the 60 min, 58 % at 94 min). Why, as we read it: a
  re-plan starts a new chunk from a state that does not show where in the grasp dwell the hand
  is (the fingers' joints are out of the policy's state by design, round 3) nor the
  per-episode offset of the demo's operator; inside one chunk the plan is one demo's.
  Shortening the executed part to 20 (more re-plans) halves PickPlace (38 %). **ACT's temporal
  ensembling** (a prediction every step, the overlapping chunks averaged: `--eval-arg
  temporal_ensemble_coeff=0.01 --eval-arg n_action_steps=1`, `syn100_c80_s12000_te`) gives
  Stack 56 %, the same as the whole chunk's 58 % (5 seeds won, 6 lost, p 1.0) and above the
  half chunk's 38 % (9 won, 0 lost, p 0.004); PickPlace (`pp100_hold1_s6000_te`, 12:05 UTC)
  78 %, between the half chunk's 74 % (p 0.73) and the whole chunk's 86 % (1 won, 5 lost, p
  0.22). What costs is switching abruptly from one chunk's plan to the next, not predicting
  often; ensembling is not better than the whole chunk on either task, so the recipe runs the
  whole chunk.
- **What still fails, running the whole chunk** (`uv run python -m benchmarks.il.failures RUN
  --step STEP --episodes 20 --n-action-steps 80`, new option): PickPlace (6000) 18 of 20
  succeed, 1 not lifted (closed 27 mm beside the cube, 13 mm high), 1 held but never over the
  bin; TakeKnife (4000) 19 of 20, 1 not lifted (closed 50 mm off the handle); Stack (12000)
  8 of 20: **not lifted 5** (closed 22-37 mm from cube A's centre), not over B 4, not on B 2,
  on B but no success 1. The grasp's precision is now the first failure on every task; on
  Stack it is a quarter of the rollouts.
- **TakeKnife, first run**: 100 synthetic-operator demos (`collect` kept 100 of 104 in 175 s
  with 2 Ray workers), the PickPlace recipe without the tail (TakeKnife's success is the hold
  itself), `uv run python -m benchmarks.il.run --work /work/il-syn --name tk100 --task
  take-knife --source synthetic --demos 100 --collect-workers 2 --policy-arg chunk_size=80
  --policy-arg n_action_steps=40 --steps 4000 --save-freq 2000 --eval-episodes 50 --eval-batch
  10` (10:02-10:59), loss 0.207: 64 %, 86 % running the whole chunk (above).
- **Diffusion Policy, first run (issue item 4): 0 % at 4000 steps.** `lerobot[diffusion]`
  (diffusers) is now a dependency. LeRobot's Diffusion with a horizon that spans the grasp
  dwell (64, down_dims 128/256/512) cost 2.55 s per step at batch 64 here (8000 steps = 5.7 h;
  stopped at step 45); sized for the CPU (horizon 32, down_dims 64/128/256, 24 actions run,
  DDIM with 10 denoising steps; now the recipe's `--policy diffusion`), 0.5-0.7 s per step:
  `uv run python -m benchmarks.il.run --work /work/il-syn --name dp32_pp100_hold1 --task
  pick-place --source synthetic --demos 100 --success-hold 1 --policy diffusion --policy-arg
  horizon=32 --policy-arg n_action_steps=24 --policy-arg "down_dims=[64,128,256]" --steps 6000
  --save-freq 1000` (11:04-11:45 UTC, stopped after its 4000-step checkpoint, 40 min, loss
  0.030; 20 min of it beside ACT evaluations), then `--from-run dp32_pp100_hold1:4000 --name
  dp32_pp100_hold1_s4000`: **0 of 50** on the seeds where ACT gets 86 % with the same demos.
  `benchmarks.il.failures` (6 seeds): it never comes within 3 cm of the cube (closest 32-76
  mm; it closes 5-22 cm above it). Diffusion policies are trained far longer than this
  (`lerobot-train`'s default is 100k steps: ~17 h at this CPU's 0.6 s per step, a GPU job);
  4000 steps says nothing about the data, which ACT learns.
- The recipe now runs the whole chunk: `n_action_steps` follows `chunk_size` unless given
  (`benchmarks/il/run.py`); `benchmarks.il.failures --n-action-steps N` rolls out as
  `--eval-arg n_action_steps=N` does; `benchmarks.il.plot` labels runs that ran part of each
  chunk ("40 of 80 run"), counts an evaluation that only changed `n_action_steps` under what
  it ran, and plots one set of eval seeds (`--eval-seed`, default 100000).
- `benchmarks/il/prepare.py`'s std floor now also widens a near-constant feature's [min, max]
  to 2 cm / 0.02 (Diffusion Policy normalises states and actions by min-max, where cube B's
  height would have had a 0.4-0.8 mm range): ACT's runs are unaffected (mean / std).
#### Round 9 (2026-12-24, 06:52-08:58 UTC): PickPlace 72 % from demos 1 s past success

Machine: the same 2-core VM (no GPU lent), one training at a time (`OMP_NUM_THREADS=1`, 2 data
workers, batch 64); a niced test run shared the first 22 min of the Stack resume.

- **Stack, the chunk-80 run trained on to 12000 steps (18 epochs of the synthetic demos):
  38 % (19 of 50)**, loss 0.175 (`uv run python -m benchmarks.il.run --work /work/il-syn --task
  stack --source synthetic --demos 100 --resume syn100_c80 --steps 12000 --name
  syn100_c80_s12000 --eval-episodes 50 --eval-batch 10`: LeRobot's resume from the stopped
  run's 9000-step checkpoint, 3000 steps in 1336 s; 94 min of training in all). Its checkpoints
  on the same held-out seeds: 3000 steps 12 %, 6000 22 %, 9000 30 %, 12000 38 %: still rising
  by ~8 points per 3000 steps at 18 epochs, where the expert's 100 demos gave 84 %. The Stack
  target (>= 80 % within 60 min) is not met; at this rate it would take ~4x the budget.
- **Where it fails** (`uv run python -m benchmarks.il.failures /work/il-syn/runs/syn100_c80
  --step 12000 --episodes 20`; `failures` now also prints the hand's last command, 0 open to
  1 closed, and whether it still touches the object): never reached 0, **not lifted 6** (the
  hand closed 21-29 mm from cube A's centre, beside it: a missed grasp, not a missing close),
  not over B 2, not on B 2, on B but no success 4 (three of them released, A not left resting
  still on B), success 6.
- **PickPlace's failures** (`failures` now knows PickPlace's and TakeKnife's stages: carry =
  over the bin's inner square, place = the task's `in_bin`; it reads the run's task from its
  recipe or dataset), the 6000-step policy (42 % held-out), `uv run python -m
  benchmarks.il.failures /work/il-syn/runs/pp100_c80 --step 6000 --episodes 20`: not reached 3,
  not lifted 3, not over the bin 1, **in the bin but never let go 5** (its hand at 0.62-1.00
  at the time limit, still touching the cube; the 8 successes released at 0.38-0.44), success
  8. A quarter of the episodes carry the cube into the bin and keep holding it.
- **The success-hold tail, tried for that release** (the issue's "success-hold tails"): the
  demos end 1/3 s into their success (10 frames), i.e. just after the operator's hand opens;
  recorded again with the new `--success-hold 1` (30 frames: the rest of the release dwell and
  the retreat; `uv run python -m benchmarks.il.run --work /work/il-syn --name pp100_hold1
  --task pick-place --source synthetic --demos 100 --success-hold 1 --collect-workers 2
  --policy-arg chunk_size=80 --policy-arg n_action_steps=40 --steps 4000 --save-freq 2000
  --eval-episodes 50 --eval-batch 10`; kept 100 of 120 in 382 s with 2 Ray workers). The
  operator's hand at the demos' last frame is the same either way (median 0.12 vs 0.14 of
  closed; 70 % of demos end below 0.2): the tail adds the retreat, not a wider opening.
  **4000 steps (28 min of training): 72 % (36 of 50)** held-out, loss 0.222, against 38 % (19
  of 50) for the same recipe and steps on the 1/3 s demos (`pp100_c80_s4000`), the same seeds
  100000-100049: 19 seeds succeed only with the longer tail, 2 only without (exact McNemar p
  0.0002). **The PickPlace target (>= 80 %) is not met, but this is the largest gain of any
  change so far, and within 30 of the 60 minutes.** Its failures (`uv run python -m
  benchmarks.il.failures /work/il-syn/runs/pp100_hold1 --episodes 20`): not lifted 4 (the
  hand closed 10-31 mm beside the cube and 11-16 mm high), in the bin but still touching 1,
  success 15; **in the bin and never let go: 0, against 5 of 20.** Why the tail matters this
  much, as we read it: ACT's chunk of 80 actions starting in the last 80 frames of a demo runs
  past the demo's end, and LeRobot pads it and masks the padded targets out of the loss
  (`action_is_pad`), so with a 10-frame tail the release and what follows it are supervised by
  a handful of frames per demo; with 30 frames of release dwell and retreat, "in the bin ->
  open and go up" is in every chunk that ends a demo. (99 of the 100 demo seeds are the same in
  both recordings: one episode did not hold its success for the full second.)
- **The same on Stack does not show it (yet)**: 100 synthetic Stack demos recorded with
  `--success-hold 1` (kept 100 of 142 in 346 s, the same 100 seeds as the 1/3 s demos), the
  same recipe, **3000 steps (22 min): 2 % (1 of 50)** against 12 % (6 of 50) for
  `syn100_c80_s3000` on the same seeds (6 seeds lost, 1 won: exact McNemar p 0.13, i.e. no
  measured difference either way at this length; loss 0.239 vs 0.237). Its failures (`uv run
  python -m benchmarks.il.failures /work/il-syn/runs/syn100_hold1 --episodes 20`): not
  reached 2, not lifted 3, **lifted but never over B 12**, not on B 2, no success 1: at 3000
  steps Stack's policies fail before the release matters; whether the tail helps there at
  12000 steps was not run. So `--success-hold` stays an option of the recipe, not its
  default, and collect's own default (1/3 s) is unchanged.
#### Round 8 (2026-12-24, 03:29-05:50 UTC): the VAE's latent collapses; PickPlace

Machine: the same 2-core VM, quiet at the start (load 1-2 before; ~2-3 with one training:
`OMP_NUM_THREADS=1`, 2 data workers, batch 64). No GPU lent.

- **The VAE run trained on to 6000 steps: 24 % (12 of 50)**, loss 0.208 (`syn100_c80_vae1_s6000`;
  LeRobot's own resume of `syn100_c80_vae1_s3000`, `lerobot-train --config_path=<run>/train/
  checkpoints/003000/pretrained_model/train_config.json --resume=true --steps=6000
  --save_freq=1500`, 03:29-04:01 UTC, 1902 s, 7 min of it beside a niced test; then `--from-run
  syn100_c80_vae1_s3000:6000`): 62 min of training in all, vs 26 % at its 3000 steps and 22 %
  at 6000 steps without the VAE (45 min). `benchmarks.il.run --resume NAME --steps N` now does
  this resume and the evaluation in one command and sums the processes' training time
  (`train_info.json` segments); this run's second segment was written from its start / end
  times (the command came after it).
- **Why the VAE changes nothing: its latent collapses.** `lerobot-train`'s own log of the run
  reads `kld_loss:0.000` from step ~400 to 6000 (0.414 at step 100): the posterior equals the
  prior, so the latent carries no information, and at inference (z = 0) the policy is a
  deterministic decoder like the one without the VAE. Their L1 losses agree step for step
  (0.237 at 3000 both; 0.208 vs 0.205 at 6000). Round 7's reading (the VAE models the
  per-episode offsets) is refuted by that log: 26 % vs 12 % at 3000 steps was run-to-run
  spread (p 0.13), and at 6000 steps the two are 24 % and 22 %. The VAE costs 1.5x per step
  for nothing on these demos; the recipe keeps `use_vae=false`.
- Its failures at 6000 steps (`uv run python -m benchmarks.il.failures
  /work/il-syn/runs/syn100_c80_vae1_s3000 --step 6000 --episodes 20`): A not reached 1, not
  lifted 4, not over B 4, not on B 5, placed but not stacked 3, success 3. The no-VAE policy at
  6000 steps failed the reach 8 times: which stage fails first moves between runs of the same
  loss, another sign that the 20-seed failure mix is mostly spread.
- **What half of a training step is: LeRobot's reader.** `OMP_NUM_THREADS=1 uv run python -m
  benchmarks.il.step_cost --dataset /work/il-syn/stack_synthetic_state_nohand --samples 32
  --rounds 2` (new `--dataset`; beside the PickPlace training): 2.99 / 4.77 / 7.42 CPU ms per
  sample at chunk 20 / 40 / 80, i.e. 0.48 s of data-loader CPU per batch of 64 at chunk 80,
  as much as the update itself (0.41 s): each sample's chunk is 80 Arrow rows formatted
  through `datasets` (a copy without the three `next.*` columns read at 1.04x, a side
  script). On 2 cores the loader and the update share the machine, so a longer chunk costs
  in both halves.
- **PickPlace, first run**: `collect --task pick-place --interface oat --source synthetic
  --workers 2` (through `benchmarks.il.run --collect-workers 2`) kept 100 of 119 attempts in
  9 min (04:01-04:10 UTC, beside the VAE run's evaluation); 424 frames per demo, close -> lift
  38 frames median, 1-2 closes per demo. Trained without the VAE, chunk 80 / 40 (`uv run python
  -m benchmarks.il.run --work /work/il-syn --name pp100_c80 --task pick-place --source
  synthetic --demos 100 --policy-arg chunk_size=80 --policy-arg n_action_steps=40 --steps 8000
  --save-freq 2000`, 04:12-05:02 UTC, 0.34-0.61 s per step, slower as it went; stopped at ~6100
  steps), each checkpoint evaluated with `--from-run pp100_c80:STEP` on seeds 100000-100049:
  **4000 steps (30 min): 38 % (19 of 50)**, loss 0.220; **6000 steps (48 min, inside the
  issue's 60): 42 % (21 of 50)**, loss 0.202. Then trained on from the stopped run's 6000-step
  checkpoint with the new `--resume` (`... --resume pp100_c80 --steps 8000 --save-freq 2000
  --name pp100_c80_s8000`, 05:27-05:46 UTC, 1105 s; the stopped first process closed at its
  6000-step checkpoint, 2874 s): **8000 steps (66 min): 38 %**, loss 0.189: flat from 4000
  on, within the spread. **The PickPlace target (>= 80 %) is not met**;
  the same recipe gives the synthetic operator's PickPlace demos about twice Stack's success
  at equal training (22 % at 6000 steps). Its failures were not classified (`failures` knows
  Stack's stages only).
- **A fit check: the Stack policy does not redo its own demos either.** `uv run python -m
  benchmarks.il.failures /work/il-syn/runs/syn100_c80 --step 9000 --episodes 30
  --training-seeds` (new: the rollouts on the first 30 demos' own seeds, which lerobot-eval's
  consecutive seeds cannot reach, since collect skipped the seeds it did not keep): **15 of 30
  succeed (50 %)**, vs 30 % held-out; failed at reach 1, grasp 2, carry 1, place 7 (cube A
  carried over B but never resting on it), placed but not stacked 4. So at 9000 steps the
  policy has not fit the synthetic demos in closed loop. 9000 steps x 64 samples are 13.5
  epochs of these demos (twice the expert's length), where the expert's 100 reached 84 %
  held-out at 18 epochs: the next suspects are the epochs (which the 60 min do not buy on
  this CPU) and the placing (the synthetic carry -> release is 178 frames vs the expert's 84).
#### Round 7 (2026-12-24, 00:33-02:40 UTC): chunk 80: 22 % at 45 min, 30 % at 72 min; VAE 26 % at 30

Machine: the same 2-core VM, quiet (load 1.3 before the start, ~3 with the training alone:
`OMP_NUM_THREADS=1`, 2 data workers, batch 64, 0.38-0.45 s per step; the 6000-step
checkpoint's evaluation and `failures` ran beside it, 0.53 s per step over steps 6000-9000).
The recipe is round 6's `syn100_c80_s3000` (ACT dim 128, no VAE, chunk 80 / 40 action steps,
lr 3e-4, absolute actions, no hand joints) on the same 100 synthetic demos, trained in one run
with checkpoints every 3000 steps (`uv run python -m benchmarks.il.run --work /work/il-syn
--name syn100_c80 --task stack --source synthetic --demos 100 --policy-arg chunk_size=80
--policy-arg n_action_steps=40 --steps 12000 --save-freq 3000`), each checkpoint evaluated on
the held-out seeds 100000-100049 with `--from-run syn100_c80:STEP`. The run was stopped after
the 9000-step checkpoint for the CPU (the test suite); 12000 was not reached.

- **6000 steps (45 min of training, inside the issue's 60): 22 % (11 of 50)**, loss 0.205
  (`syn100_c80_s6000`); **9000 steps (72 min): 30 % (15 of 50)**, loss 0.187
  (`syn100_c80_s9000`). Chunk 40 needed 12000 steps (59 min) for 12 %; 30 % vs that 12 %:
  Fisher p 0.048; 22 % vs 12 %: p 0.29. Still rising with training at the stop. **The Stack
  target (>= 80 % within 60 min) is not met for the synthetic operator's demos.**
- Where the 6000-step policy fails (`uv run python -m benchmarks.il.failures
  /work/il-syn/runs/syn100_c80 --step 6000 --episodes 20`): **A not reached 8** (its tcp stops
  30-54 mm from cube A and never comes closer), not lifted 2, not over B 1, not on B 1, placed
  but not stacked 4, success 4 (8 of 20 seeds reached the last stage). The reach is back as the
  first failure with the longer chunk (chunk 40 at 12000 steps: 3): 40 actions run open loop
  from a state 1.3 s old, and the synthetic demos' reach is slow and corrected late.
- **What differs in the data, per phase** (100 demos each, the parquet columns; close = the
  hand command crossing 120 of 255, lift = cube A 1 cm up): the reach takes 171 frames median
  (the expert 81), close -> lift 46 (34), lift -> release 178 (84), release -> end 18 (13);
  **both sources close exactly once in every demo** (no retries); the frames with the wrist
  target still for >= 10 frames are fewer in the synthetic demos (30 median vs the expert's
  58). At the close the tcp is 8.8 mm median / 16 mm p90 off cube A's centre in x-y (the expert
  0.2 mm): the operator's misjudged cube position on the focal guess, a per-episode offset the
  state cannot show. The open hand retargets to a command of 31 median (p90 63) of 255 (the
  expert 0). So the synthetic demos are slower and vary per episode, not idle or multimodal in
  their sequence. Our hypothesis: ACT without its VAE (the recipe, sized for the unimodal
  expert demos) regresses to their mean.
- **ACT's VAE back on, one VAE encoder layer** (to keep the step affordable: 0.6 s per step
  vs 0.4 without), the same 100 demos, chunk 80 / 40, 3000 steps (`uv run python -m
  benchmarks.il.run --work /work/il-syn --name syn100_c80_vae1_s3000 --task stack --source
  synthetic --demos 100 --policy-arg chunk_size=80 --policy-arg n_action_steps=40 --policy-arg
  use_vae=true --policy-arg n_vae_encoder_layers=1 --steps 3000`, 02:06-02:40 UTC, 30 min of
  training, part of it beside a niced test run): **26 % (13 of 50)** vs 12 % without the VAE at
  the same 3000 steps (Fisher p 0.13), about what the run without it reached at 9000 steps (30
  %, 72 min). Consistent with the hypothesis, not yet significant; loss 0.234 (L1 + 10 x KL,
  not comparable with the runs without the VAE). Its failures (`uv run python -m
  benchmarks.il.failures /work/il-syn/runs/syn100_c80_vae1_s3000 --episodes 20`): A not
  reached 1 (the no-VAE policy at 6000 steps: 8), not lifted 2, not over B 3, not on B 5,
  placed but not stacked 5, success 4: the reach is no longer the first failure; placing is.
  Next: the VAE run trained to 6000-9000 steps
  (45-90 min here) and its failures; chunk 80 without it to 12000.
- `uv run python -m benchmarks.il.plot` now draws a run whose chunk differs from the recipe's
  as its own line (`stack_success_vs_demos.png`: synthetic, chunk 80, 100 demos: 30 %, 9000
  steps; with the VAE its own line too), each point labelled with its training steps; it had
  taken the longest-trained run per (source, demos) whatever its settings.
#### Round 6 (2026-12-23, 21:22-23:45 UTC): 100 synthetic-operator demos: 12 % held-out

Machine: the same 2-core VM, quiet at the start (load 1-2); each training ran alone at nice 0
(`OMP_NUM_THREADS=1`, 2 data workers, batch 64: 0.29 s per step), with niced experiments
beside it (load 5-7). The recipe is round 5's (ACT `dim_model` 128, no VAE, chunk 40 / 20,
lr 3e-4, absolute actions, no hand joints); evaluation on the 50 held-out seeds
100000-100049.

- **Recording**: `uv run collect --task stack --interface oat --source synthetic --episodes
  100 --cameras front --camera-size 32x32 --workers 2` kept 100 of 142 attempts (the synthetic
  operator's own Stack success here is 70 %) in 7 min with the merge (`benchmarks.il.run
  --collect-workers N` now does the same).
- **100 synthetic demos, 12000 steps** (`syn100`; 18 epochs, the same as `abs100` at 6000
  steps, since these demos are twice as long: 424 vs 212 frames median), **59 min of
  training** (inside the issue's 60): **12 % (6 of 50)**, loss 0.167 (the expert's 0.061);
  its 3000-step checkpoint 0 % (`syn100_s3000`). **The Stack target is not met for the
  synthetic operator's demos** (84 % for the expert's at the same epochs).
- Where it fails (`benchmarks.il.failures`, 20 seeds): A not reached 3, not lifted 6, not over
  B 3, not on B 4, not released 1, success 3 (30 synthetic demos: 15 never reached A). More
  demos fixed the reach, as for the expert; the grasp is now the first failure.
- **What differs in the data** (`benchmarks.il.inspect_demos` and the parquet columns): the
  wrist target's frame-to-frame second difference is 1.9 mm median / 7.0 mm p95 (the
  expert's 0 / 3.3: the detector error model's jitter and the operator's corrections, which
  the state cannot predict); close -> lift takes 33 frames median, 45 p90, 48 max (the expert
  27 always), so a 40-frame chunk re-planned every 20 frames often ends before the lift.
- **Smoothing the wrist target does not help at 3000 steps**: `--smooth-actions 9` (a centred
  9-frame moving average of position and rotation, per episode; new) gives 2 % (1 of 50,
  loss 0.216) vs 0 % unsmoothed at the same 3000 steps (loss 0.224): the jitter is not what
  makes these demos hard to fit.
- **A chunk that spans the longer grasp does**: chunk 80 / 40 action steps (`--policy-arg
  chunk_size=80 --policy-arg n_action_steps=40`, `syn100_c80_s3000`), the same 100 demos and
  3000 steps: **12 % (6 of 50)**, what chunk 40 reached only after 12000 steps, and 0 % for
  chunk 40 at 3000 (6 vs 0 of 50: Fisher p 0.03; 33 min of training at load ~6 beside the test
  suite: 0.67 s/step, the longer chunks cost data-loading time). Failures (20 seeds): A not
  reached 3, not lifted 5, not over B 7, not on B 2, not released 2, success 1. Next: chunk 80
  trained to 12000 steps (~60 min quiet), and the grasp hold itself (the stabiliser's 27-48
  frames of a still wrist, which the state cannot time without the hand's joints).
#### Round 5 (2026-12-23, 18:10-20:25 UTC): absolute actions and 100 expert demos: 84 % held-out

Machine: the same 2-core VM, load average 13-22 (three other engineers' jobs, their CPU group
at autogroup nice 10; the trainings at nice 0, two at a time, `OMP_NUM_THREADS=1`, 2 data
workers, batch 64: 0.5-1.0 s per step). The recipe is round 4's (ACT `dim_model` 128, no VAE,
chunk 40 / 20 action steps, lr 3e-4, no hand joints in the state); every evaluation is on the
50 held-out seeds 100000-100049 unless said. Commands are in the JSONs (names below).

- **Absolute actions beat relative at equal training** (expert, 30 demos): 2000 steps **14 %**
  (`abs30_s2000`) vs 4 %; 3000 steps **30 %** (`abs30`, loss 0.075, 37 min) vs 24 %. So
  `--actions absolute` is now the default. A chunk of absolute targets executed open loop
  points at places (cube A's xy, B's top) that the state names; a chunk of relative offsets
  integrates, and round 4's slow descent was its self-consistent slow fixed point.
- **The hand's joints still hurt** with absolute actions: 3000 steps with `--hand-state`
  (`abs30h`, loss 0.073): **14 %** vs 30 % without.
- **Temporal ensembling does not help**: `abs30` evaluated with `--eval-arg
  temporal_ensemble_coeff=0.01 --eval-arg n_action_steps=1` (`abs30_te`): 28 % vs 30 %.
- **100 demos: 44 % at 2000 steps, 56 % at 4000.** `collect --task stack --interface expert`
  kept 60 of 60 more demos (seeds 40-99, 6 min, 107 Hz loop); the same recipe on the first 100
  (`abs100`: 12 epochs, loss 0.071, 51 min of training at load ~15; `abs100_s2000` is its
  2000-step checkpoint): **56 % (28 of 50)**, the best policy of this recipe so far; target
  80 %, not met. Resumed with `lerobot-train --config_path=<abs100>/train/checkpoints/004000/
  pretrained_model/train_config.json --resume=true --steps=6000` and evaluated with
  `--from-run abs100:6000` (`abs100_s6000`; 6000 steps = 18 epochs, loss 0.061, 77 min of
  training in all, 26 of them resumed at load ~6): **84 % (42 of 50) on seeds 100000-100049**
  and **82 % (41 of 50)** on the next 50 (`--eval-seed 100050`, `abs100_s6000_b`). **The
  Stack target (80 %) is met for the scripted expert's demos** (the clean-data control),
  not yet for the synthetic operator's, which is what the issue's target names (below).
  Held-out success vs training steps at 100 demos: 44 % (2000), 56 % (4000), 84 % (6000):
  still rising.
- **Where the rollouts fail** (`uv run python -m benchmarks.il.failures <work>/runs/<name>
  [--step N] --episodes 20`, new: the held-out seeds 100000-100019 stepped in-process and
  classified from the simulator's poses by the first stage not reached (reach: tcp within 3
  cm of A; lift: A 2 cm up, touched; over B: within 2 cm laterally, held); its rollouts are not
  lerobot-eval's batched ones, so a seed near a threshold can land differently: `abs30` has 6
  of 20 here, 5 of 20 in its lerobot-eval on the same seeds):

  | run | A not reached | not lifted | not over B | not on B | not released | success |
  | --- | ---: | ---: | ---: | ---: | ---: | ---: |
  | relative, 30 demos, 3000 steps (round 4) | 5 | 2 | 8 | 1 | 1 | 3 |
  | absolute, 30 demos, 2000 steps | 9 | 3 | 5 | 1 | 0 | 2 |
  | absolute, 30 demos, 3000 steps | 8 | 1 | 3 | 1 | 1 | 6 |
  | absolute + hand joints, 30 demos, 3000 | 9 | 1 | 7 | 0 | 0 | 3 |
  | absolute, 100 demos, 4000 steps | 3 | 0 | 3 | 3 | 0 | 11 |
  | **absolute, 100 demos, 6000 steps** | **0** | 2 | 1 | 0 | 1 | **16** |
  | absolute, 10 demos, 2000 steps (10 seeds) | 7 | 1 | 2 | 0 | 0 | 0 |
  | synthetic operator, absolute, 30 demos, 3000 | 15 | 4 | 1 | 0 | 0 | 0 |

  With 30 demos the first failure is the reach: the arm stops 3-8 cm from cube A. The policy
  has seen 30 cube placements in a five-dimensional space (A's x, y, yaw, B's x, y) and does
  not interpolate between them; 100 demos cut the reach failures from 8 to 3 of 20. The data
  count, not the architecture, is the lever at this size (`uv run python -m benchmarks.il.plot`
  makes `stack_success_vs_demos.png` and the table below from the JSONs).
- **Demo count** (expert, absolute, no hand joints, held-out 50; the longest-trained run per
  count; the counts were not trained for equal steps: each ran as long as the CPU allowed):

  | demos | train steps (epochs) | success | 95 % CI |
  | ---: | ---: | ---: | --- |
  | 10 (`abs10`) | 2000 (60) | 0 % | 0-7 % |
  | 30 (`abs30`) | 3000 (30) | 30 % | 19-44 % |
  | 100 (`abs100_s6000`) | 6000 (18) | 84 % | 71-92 % |

  (`uv run python -m benchmarks.il.plot` prints it and draws
  `benchmarks/results/il/stack_success_vs_demos.png`, with the synthetic operator's 30-demo
  point.) 10 demos do not generalise at any length (60 epochs, 7 of 10 never reach cube A); 25
  and 50 were not run.
- **The synthetic operator's demos do not teach yet**: the first 30 of the 33 recorded in round
  4 (`syn30abs`, absolute, 3000 steps = 14 epochs of its 429-frame demos, loss 0.188 where the
  expert's data reach 0.075): **0 of 50**; 15 of 20 never reach cube A. `inspect_demos`: idle
  frames 16 % (expert 47 %), close -> lift 38 frames (27). Its demos are twice as long and the
  loss three times as high: the operator's approach wanders (detector noise, the wrist
  estimate's drift, its corrections), so at equal steps the policy sees half as many
  demonstrations' worth of epochs and a noisier target. Not fixed this round; the next
  experiment is 100 of them (the issue's budget) at the expert's epochs.
- **Keyboard and SpaceMouse sources** can now be recorded (`collect --interface keyboard
  --source synthetic`, `--interface spacemouse --source synthetic`: `collect bench`'s operator
  model on the simulated device; `benchmarks.il.run --source keyboard|spacemouse`), tested in
  `tests/collect/test_simulated_devices.py`. Not trained: beside two trainings (load ~18) each
  recorder kept 2-3 episodes in its first 5 minutes, so 30 of each would have taken ~50 min of
  the CPU the trainings needed; stopped there. The source table of deliverable 3 is not made.
- **Image-based recipe** (`--obs pixels`, new: the front + wrist cameras recorded at
  `--camera-size` (96x128 default), kept through `lerobot-edit-dataset`, ACT with its ResNet-18
  trained from scratch (no pretrained weights offline), `lerobot-eval --env.obs_type=
  pixels_agent_pos`; toy test in `test_il_recipe.py`). Bounded run (`pix10`): 10 expert demos,
  batch 8, 300 steps, 637 s of training (2.1 s per step at load ~15), loss 0.245: **0 of 10**
  held-out, as expected at 1.1 epochs. What a run that could work needs, from the state-based
  runs (no claim beyond that): the 100 demos at >= 12 epochs, i.e. 21,300 frames x 12 / 8 =
  ~32,000 steps at batch 8, which is ~19 h at this CPU's 2.1 s per step; not run here (no GPU
  is lent to this task).
- **Not reached**: PickPlace, TakeKnife, Diffusion Policy (the recipe has its settings, no run
  fitted in the CPU left), the source comparison.

#### Round 4 (2026-12-23): the gripper's joints out of the policy's state, and what that leaves

Machine: the same 2-core VM, load average 10-32 from the other engineers' jobs; each training in
its own session at nice 0, `OMP_NUM_THREADS=1`, batch 64: 1.2 s per step (chunk 20) and 1.5-3.3
s (chunk 40). Data: `collect --task stack --interface expert --episodes 40 --cameras front
--camera-size 32x32` kept 40 of 40 (seeds 0-39, 4.9 min); `inspect_demos`: idle frames 47 %,
close command to lift median 27 frames, success hold 4.7 %. Every run trains on the first 30
(ACT dim 128, no VAE, lr 3e-4, relative actions) and is a fit check on seeds 0-9.

- **New: one state layout** (`gym_oat.state.policy_state` for the dataset copy, `PolicyState` in
  `gym_oat/<Task>-v0`): `--hand-state` (default **off**: the hand's joints are left out of
  `observation.state`, env `hand_state=false`), `--state-velocity`, and `--hand-noise STD` (the
  copy's hand joints + seeded Gaussian noise; the env shows the true ones).
  `tests/benchmarks/test_il_expert_data.py` replays a recorded episode in the env a policy is
  evaluated in and checks the copy's states frame by frame; `--from-run NAME:STEP` now reads the
  layout the run trained with (`recipe.json`) and has a test (`test_il_recipe.py`).
- **Without the gripper's joints the copycat loop is gone.** `closedloop_check CKPT
  stack_expert_state_rel_nohand --n-action-steps 20` on demo 0, chunk 40 at 1000 steps (loss
  0.163): the arm follows the demo's route to cube A (state within 0.05-0.12 rad of the demo's
  at the same frame over steps 18-78) and the hand command stays at 0-6 of 255 until step 66
  (round 3 with the joints: 25 at step 9, fully closed on nothing by step 29).
- **What breaks instead is a hidden state at the grasp.** Once the arm stands at the cube,
  nothing the policy sees changes while the gripper closes (the cube does not move until the
  lift), so "just arrived" and "closed for 0.6 s" are the same input, and the demos lift only
  after the latter. Chunk 20 (step 500, `closedloop_check` only; the run was stopped there for
  CPU): the policy stands at the cube with the hand at 185 for the rest of the episode and never
  lifts. Chunk 40 (long enough for the 27-frame close -> lift): it descends with half the demo's
  lead (z offset -26 mm where the demo has -45), closes early (hand 243 at step 84, demo 102),
  the gripper closes on nothing (0.78 rad; 0.45-0.58 on a cube), and it then stands there, the
  hand command cycling 212-258 with each chunk. **0 of 10** at 500 steps (`--eval-arg
  n_action_steps=40`) and at 1000 (20); best reward per episode 0.02-0.23 (0.1 = tcp at cube A).
- **With the joints and chunk 40** (`--hand-state`, 500 steps, loss 0.185): the same slow
  descent (z offset -12 to -14 mm at steps 60-66, demo -44/-45) and early close (67 at step 72,
  demo 0); the gripper closes on nothing (0.78 rad) and the policy then lifts and carries
  nothing towards cube B (y offsets +45-69 mm): round 3's failure, chunking does not remove it.
- **The slow descent is a second hidden state: the arm's speed.** A relative action is the
  demonstrator's lead over the arm (~velocity x latency); the descent starts from rest above the
  cube, and a policy that sees positions only predicts the small lead of "just starting", which
  keeps the arm slow: a self-consistent slow fixed point. Hence the run below: velocities back
  in, but now of the arm and the ee only (`--state-velocity` without the hand's joints; round
  3's velocities included the gripper's, the strongest copycat cue).

- **With the joints + 0.1 rad of noise on them in training** (`--hand-state --hand-noise 0.1`,
  chunk 40, 500 steps, loss 0.190): **0 of 10**, best reward 0.02-0.16; `closedloop_check` shows
  the same slow descent (z offset -15 / -12 mm at steps 60 / 66) and early close (hand 78 at
  step 72, demo 0), closed on nothing by step 90, then a lift and a carry with nothing in the
  hand.
- **Velocities of the arm and the ee, no hand joints** (`--state-velocity`, chunk 40, 500 steps,
  loss 0.166, the lowest of the four at 500 steps): **0 of 10**, best reward 0.02-0.11. Not
  borne out at this length: the descent is as slow (z offset -18 / -14 mm at steps 60 / 66, demo
  -44 / -45) and the close as early (hand 55 at step 72, demo 0); but this policy, with no hand
  state at all, lifts after the close, carries towards cube B, lowers and opens (hand 255 -> 7
  by step 216): the task's whole sequence, with nothing in the hand. Its wrist_3 angle is
  0.3-0.5 rad off the demo's from step 6 on.
- **Longer training is what moves it: the first successes.** At 16:18-16:29 UTC the load fell to
  1-4 (`uptime`) and the same run (the recipe's defaults, no hand state) got 2000 steps in 9.4
  min (0.2-0.3 s per step): `uv run python -m benchmarks.il.run --task stack --source expert
  --demos 30 --steps 2000 --save-freq 500 --fit-check --eval-episodes 10 --eval-batch 5 --name
  e30nh_c40_long --work /work/il-scratch` (20 epochs, loss 0.111; its losses to step 1000 are
  the chunk-40 run's above, same seed): **3 of 10 on its own training seeds** (seeds 0, 5, 6),
  where every run of 5-10 epochs got 0. On 50 held-out seeds (`--from-run
  e30nh_c40_long_fitcheck --eval-episodes 50 --eval-batch 10 --name c40long_heldout50`,
  16:29-16:31 UTC, load 1-3): **2 of 50 (4 %)**, target 80 %: far from it, but the first policy
  of the recipe that stacks at all.
- **3000 steps: 24 % held-out.** The same recipe trained on to 3000 steps (lead, 16:36-16:57
  UTC, load 2-5 with the test suite running beside it: 1271 s; `uv run python -m
  benchmarks.il.run --work /work/il-scratch --name e30nh_c40_6k --task stack --source expert
  --demos 30 --steps 6000 --save-freq 1500 ...`, stopped after its 3000-step checkpoint for the
  session's end), evaluated with `--from-run e30nh_c40_6k:3000 --eval-episodes 50 --eval-batch
  10 --name e30nh_c40_s3000_heldout50`: **12 of 50 (24 %)** on seeds 100000-100049. Success
  on held-out seeds vs training steps: 4 % at 2000 (20 epochs), 24 % at 3000 (30 epochs).
  Resumed with LeRobot's own resume (`lerobot-train --config_path=<run>/train/checkpoints/
  003000/pretrained_model/train_config.json --resume=true --steps=4500 --save_freq=1500`,
  17:22-17:28, load ~1, 4.4 steps/s, loss 0.077; its JSON's `train_wall_s` counts the pause
  between the stop and the resume) and evaluated the same way (`--from-run e30nh_c40_6k:4500
  --name e30nh_c40_s4500_heldout50`): **7 of 50 (14 %)**. So success is not monotone in the
  steps at this size (24 % -> 14 % while the loss fell 0.09 -> 0.077): more epochs alone do not
  close the gap to 80 %; checkpoint selection on a validation seed set, more demos, and the
  hidden grasp dwell are the next suspects.
- **The recipe's defaults are now these runs' settings**: no hand joints in the state, ACT chunk
  40 / 20 action steps, no VAE, lr 3e-4, relative actions, no velocities (`--hand-state`,
  `--state-velocity` and `--policy-arg` change them). None of them succeeds yet; they are the
  defaults because chunk 20 without the hand's joints never lifts, and velocities did not raise
  the reward at 500 steps.
- **What makes OAT data learnable, as measured so far (stack, clean expert data):** the recorded
  state is exact and the env agrees with it; the copycat loop through the gripper's joints is
  real and removing them removes it; what is left is (1) a grasp dwell that is hidden state once
  the joints are gone (ACT's chunk must be longer than close -> lift, 27 frames here, or the
  policy needs *some* "closed" signal) and (2) a descent that every variant runs at a third to a
  half of the demos' lead, so the close (timed by the chunk) starts while the arm is still going
  down (z offset -8 to -12 mm when the hand command passes 36-92 at step 72) and the 2F-85
  closes on nothing. (2) is common to all four variants at 500-1000 steps (5-10 epochs on 30
  demos, loss 0.16-0.21 and still falling): under-fitting of the fast phases is the first
  suspect, and the 2000-step run (20 epochs, 3 of 10) bears it out: on this CPU the epochs, not
  the data, were the limit. Not reached this round: >= 40 epochs, the synthetic-operator data
  (33 stack demos of 44 attempts are recorded in `/work/il-scratch/stack_synthetic_raw`, seeds
  in its `oat_episodes.jsonl`), PickPlace, TakeKnife, the demo-count sweep.

#### Round 3 (2026-12-21): the clean-data control, and a feedback loop through the gripper

Machine: the 2-core VM shared with ~6 other engineers' jobs, load average 11-25 throughout
(Linux autogroups share the CPU per session, so `nice` ranks jobs only within one session; each
training ran in its own session at nice 0 with `OMP_NUM_THREADS=1` and got ~0.3-0.5 of a core:
1.1-4 s per lerobot-train step at batch 128, half of it the data loader). Every figure below is
from these runs, none from an idle machine.

- **Clean data: `collect --interface expert`** (new): the task's scripted expert drives the env
  directly (no hand, no OAT pipeline, no operator latency). `collect --task stack --interface
  expert --episodes 60 --cameras front --camera-size 32x32` kept 30 of 30 attempts (seeds 0-29,
  stopped at 30 for CPU; 213 frames per demo vs 437 for the synthetic operator; idle frames
  47 %: the expert dwells at each waypoint). `inspect_demos`: relative offset std 6 / 23 / 23 mm.
- **The env, the seeds, the obs keys and success detection agree with the data**: replaying a
  recorded episode's actions in `gym_oat/Stack-v0` from its logged seed reproduces every recorded
  state (max difference 0.0000 over 428 and 432 frames, synthetic demos 0 and 1) and succeeds;
  `tests/benchmarks/test_il_expert_data.py` checks the same for the training copy with relative
  actions and velocities against the env a policy is evaluated in.
- **Velocities in the state make it worse, not better** (`--state-velocity`, new:
  `gym_oat.state`, the same finite differences in the dataset copy and in the env). Expert, 30
  demos, 500 steps (10 epochs, loss 0.127): **0 of 10 on its own training seeds**, though open
  loop on the demo frames the predicted offsets are within ~2 mm and the hand command within a
  few units. `uv run python -m benchmarks.il.closedloop_check <ckpt> <copy> --state-velocity`
  shows why: from the demo's own first state the policy's first action is right, but a small
  rotation error puts wrist_3's velocity 0.1 rad/s off the demo's at step 1 and 1.5 rad/s at
  step 6; the hand command drifts to 26 of 255 by step 7, the gripper starts to move, and its
  velocity (+0.2-0.8 rad/s) is an input the policy has only seen while the demonstrator was
  closing it: it commands harder closing (65 at step 11, 119 at step 15, >255 by step 30) and
  closes on nothing. The same demo state with the gripper joints 0.1 rad more closed moves the
  predicted hand command by +25-45. This is the copycat problem: the gripper's own state (and
  even more its velocity) predicts the gripper command in the demos, so the policy copies it,
  and any error feeds back. The synthetic-operator run (19 demos, velocities, 750 steps, loss
  0.202) fails the same way (hand 28 at step 0 where the demo says 0, gripper fully closed on
  nothing, 0.78 rad vs 0.45 on a cube, by step 30): **0 of 50 held-out**.
- Without velocities (the same expert data, 250 steps) the rollout follows the demo's route for
  the first 60 steps (offsets within a few mm, but a steady 7 mm x bias against the demo's),
  then commands the close ~10 steps before the demo does (hand 105 at step 74, demo 0) and ends
  fully closed (0.78 rad): it missed cube A.
- **Without velocities it is the same loop, through the gripper's position**: the same expert
  data, 500 steps (loss 0.17): **0 of 10 on its own training seeds** (best reward 0-0.09 per
  episode). In `closedloop_check` on demo 0 the hand command is 25 at step 9 (demo: 0), the
  gripper is half closed by step 19 and fully closed (0.78 rad) by step 29; from then on the
  policy does what the demos do with a closed gripper: it carries, heading for cube B (+y
  offsets of 40-70 mm) with nothing in the hand. So the first fix to try is in the state, not
  in the training length: keep the gripper's own joints out of the policy's input (or noise
  them in training), so that the hand command has to come from where the arm and the cubes are.
  Training on to 1000 steps (20 epochs, loss 0.126, 24 min) does not change it: **0 of 10** on
  the training seeds (best reward 0.04-0.24).
- What this says about making the data learnable: the recorded state is exact and in sync
  with the env; what breaks closed loop, on clean expert data as on OAT data, is the feedback
  through the hand's own state, on top of under-training (10-25 epochs are all this CPU gave).
  Next, in order: the gripper joints (and any velocities) out of the policy's state, or noised
  in training; far longer training (the loss was still falling: 0.338 / 0.230 / 0.201 / 0.170 /
  0.126 at 100 / 200 / 300 / 500 / 1000 steps); then the synthetic data again. The demo-count
  sweep, the operator comparison, Diffusion Policy and the image recipe were not reached.

#### What the recorded stack demos ask a policy to learn (2026-12-21)

`uv run python -m benchmarks.il.inspect_demos DATASET --episodes 0,3,6 --png
benchmarks/results/il/stack_synthetic_demos.png` on the
first 19 synthetic-operator stack demos (`collect --task stack --source synthetic --episodes 100
--camera-size 48x64`, seeds 0-24, 19 of 25 kept; stopped there for CPU):

- **Relative actions are 8x tighter, but their errors integrate.** The absolute wrist target
  spans 46 / 124 / 78 mm (std, x / y / z), the offset to the current ee 6 / 19 / 15 mm: the same
  normalised error is 8x smaller in millimetres (but see the fit check below). The
  frame-to-frame jitter of every action dimension (std of the step difference / sqrt 2, on the
  relative copy of the first 12 demos) is 1-13 % of its std: the OAT stream is smooth, no
  dimension is noise-dominated.
  But the offset is the operator's *lead* over the arm (velocity x latency) and
  `observation.state` has positions only, no velocities: with one observation step the policy
  must read the lead from where the arm is, not from how it moves.
- **The gripper command is what the policy must output, and it is bimodal**: open ~40, closed
  200-255 (5 / 50 / 95 % percentiles 2 / 204 / 254 of 0-255), 13 % of the frames on the ramps.
  Every episode's first frame commands 0 (no hand seen yet), then ~40: one frame, harmless.
- **Idle frames are 16.5 %, and most must stay.** They cluster where the wrist target is frozen
  while the hand closes (the stabiliser hold of the grasp gesture; median 38 frames = 1.3 s from
  the close command to the first 1 cm of lift) and at the release. Dropping them would teach
  "lift as soon as the close is commanded", which is the failure seen in the earlier runs (the
  arm leaves cube A without it). 27 % of the idle frames are the detector losing the hand (4.5 %
  of all frames, target held): those carry no decision and could go.
- **No retries, no success-hold tail to speak of**: each kept demo has exactly one close
  command (failed attempts end at the time limit and `collect` does not keep them), and the
  success hold is 10 frames (2.3 %).
- `environment_state` holds both cubes' exact poses (position + quaternion): enough to locate
  them. The grasp yaw is the cube yaw modulo 90 deg, sampled in +-45 deg, so the rotation target
  is a continuous function of the cube quaternion except within a few degrees of +-45 deg.

#### What a training step costs on this CPU

`OMP_NUM_THREADS=1 uv run python -m benchmarks.il.step_cost --steps 4 --rounds 2` (CPU
seconds per update, batch 64, interleaved; 2 shared cores at load average 13):

| config (batch 64) | params | CPU s / update | vs VAE chunk 20 |
| --- | ---: | ---: | ---: |
| act dim128 VAE chunk 20 | 1.48 M | 0.501 | 1.00 |
| act dim128 no VAE chunk 20 | 0.67 M | 0.131 | 0.26 |
| act dim128 no VAE chunk 10 | 0.67 M | 0.094 | 0.19 |

ACT's VAE encoder (4 layers over the whole action chunk by default) is 3/4 of the update on
state inputs; the demos of one scripted plan are close to unimodal, so `use_vae=false` buys 4x
the steps. In `lerobot-train` the data loader is the other half of a step: `data_s` 0.7-1.8 s
next to `updt_s` 1.3-1.6 s (wall, `nice -n 10` at load 12-16, where the main process got ~6 %
of a core): LeRobot reads each sample's action chunk from Arrow row by row.

#### Fit check: can the recipe fit 9 demos? No, not at this training length (2026-12-21)

`uv run python -m benchmarks.il.run --task stack --demos 9 --steps 600 --batch-size 64
--policy-arg use_vae=false --policy-arg chunk_size=10 --policy-arg n_action_steps=5
--policy-arg optimizer_lr=3e-4 --fit-check --eval-episodes 5 --eval-batch 5 --name fit9
--work /work/il-scratch` (ACT 128/512, 2 encoder layers, relative actions, the first 9 of the 19
demos above; 2 shared cores at load 12-20, `nice -n 10`, `OMP_NUM_THREADS=1`): 600 steps (9.8
epochs) in 28 min, L1 0.434 / 0.339 / 0.304 / 0.273 at steps 100 / 200 / 400 / 600, still
falling. On 5 of its own training seeds: **0 of 5**, and worse than grasping late: the mean
best reward is 0.029 (the tcp never comes within ~9 cm of cube A).
`benchmarks/results/il/fit9_fitcheck_rollouts.png` (eval episodes 0 and 2, 8 frames each): one
rollout heads straight for cube B, the other pushes cube A and leaves it for cube B. The policy
has learned the coarse route between the cubes, not the grasp, on data it was trained on: this
is under-training (or a recipe bug still to find), not generalisation.

The same with `--actions absolute --steps 400 --name fit9abs` (26 min, L1 0.334 at step 100,
0.201 at 400): **0 of 5**, the arm moves to the space between the cubes and hovers (one episode
touches cube A).

Open loop on the training frames (`uv run python -m benchmarks.il.openloop_check
/work/il-scratch/runs/fit9_fitcheck /work/il-scratch/stack_synthetic_state_rel`, every 10th
frame of episodes 0 and 2, the next 5 actions): relative policy 1.6-9.0 mm per axis, hand
11-15 of 0-255; absolute policy (`.../fit9abs_fitcheck .../stack_synthetic_state`) 3.3-11.5 mm,
hand 11-16. Both are centimetre-level at most, yet both fail in closed loop on the same seeds:
the errors compound. With relative actions they integrate: the env moves towards ee + offset,
so a 5 mm bias in the predicted offset, repeated every 33 ms, is a drift velocity, not a
5 mm miss. What to try next, in this order: many more steps (10 epochs is far from a fit; the
loss was still falling in both runs), joint or ee velocities in the state (the lead needs them),
temporal ensembling (`--eval-arg temporal_ensemble_coeff=0.01 --eval-arg n_action_steps=1`) to
damp the chunk-boundary jumps, and absolute targets for the descent and grasp.

Runs of 2026-12-15 (2 cores shared with ~7 engineers, load average 12-32, `nice -n 5`,
`OMP_NUM_THREADS=1`): ACT (`dim_model` 128, `dim_feedforward` 512, 2 encoder layers, chunk 20,
10 action steps, lr 1e-4, batch 64) on the first 50 of 78 synthetic-operator stack demos,
1200 steps each (~5 epochs, far short of convergence):

- `uv run python -m benchmarks.il.run --task stack --demos 50 --steps 1200 --actions relative
  --policy-arg dim_model=128 --policy-arg dim_feedforward=512 --eval-episodes 50
  --eval-batch 10 --name rB`: trained in 49 min (wall), last logged loss 0.355 (L1 0.30 of the
  normalised action).
- the same with `--actions absolute --eval-batch 5 --name rA2`: trained in 51 min (wall), last
  logged loss 0.284 (L1 0.23; losses are not comparable across action modes, each is normalised by
its own action std).

`--from-run rB --eval-episodes 10 --eval-steps 450 --eval-batch 1 --name rB_quick10` (a quick
held-out check of rB's policy, 217 s): 0 of 10; rB's own 50-episode evaluation: 0 of 50
(seeds 100000..100049). In the rollout videos the arm descends onto
cube A and leaves without it for cube B: the probe's failure, not fixed by relative actions and
the std floor at this training length. rA2's evaluation was stopped for CPU. Every `lerobot-*`
worker had compiled torch and lerobot from source (`PYTHONDONTWRITEBYTECODE` is set on this
machine; the recipe now unsets it for its subprocesses).
Per-step cost on this load: ~2 s (model update 2.2 s, data 0.05-1.4 s); with
`OMP_NUM_THREADS=2` 16 s.

The earlier image-based run (`benchmarks/run_il.sh`: ACT on the cameras, 200 steps, 0 of 5) is
retired: its page had been edited by hand after the script wrote it, and this recipe replaces
it. Both are in the git history (commit 0d41aba).
"""


def _seeds(seeds: list[int]) -> str:
    if seeds and seeds == list(range(seeds[0], seeds[0] + len(seeds))):
        return f"{seeds[0]}..{seeds[-1]}"
    return ",".join(map(str, seeds[:5])) + ("..." if len(seeds) > 5 else "")


def uses_vae(run: dict) -> bool:
    """Whether the run's ACT trained with its VAE: `use_vae` as recorded (a bool, or the string
    `--policy-arg` gave); a run that did not set it had LeRobot's default, the VAE on."""
    return str(run.get("policy_args", {}).get("use_vae", True)).lower() != "false"


def _settings(r: dict) -> str:
    """The policy settings that differ between runs (ACT: VAE, chunk / action steps, lr)."""
    a = r.get("policy_args", {})
    if r["policy"] != "act":
        return f"horizon {a.get('horizon', '?')}/{a.get('n_action_steps', '?')}"
    vae = "VAE" if uses_vae(r) else "no VAE"
    chunk = f"chunk {a.get('chunk_size', '?')}/{a.get('n_action_steps', '?')}"
    lr = f"lr {a.get('optimizer_lr', '?')}"
    lr += " cosine to 0" if r.get("lr_schedule") == "cosine" else ""
    out = f"{vae}, {chunk}, {lr}, batch {r.get('batch_size', '?')}"
    if r.get("state_velocity"):
        out += ", state + velocities"
    if r.get("hand_state") is False:  # runs before the option saw the hand's joints
        out += ", no hand state"
    if r.get("object_relative"):
        out += ", objects relative to the ee"
    if r.get("hand_noise"):
        out += f", hand noise {r['hand_noise']:g} rad"
    if r.get("smooth_actions"):
        out += f", wrist target smoothed over {r['smooth_actions']} frames"
    if r.get("success_hold_s") is not None:
        out += f", demos end {r['success_hold_s']:g} s into success"
    if r.get("obs") == "pixels":
        out += f", cameras {r.get('cameras', '?')} {r.get('camera_size', '?')}"
    ev = r.get("eval_policy_args", {})
    te = ev.get("temporal_ensemble_coeff")
    out += f", eval: temporal ensemble {te}" if te else ""
    n_eval = ev.get("n_action_steps")
    return out + (f", eval: {n_eval} action steps" if n_eval and not te else "")


#: issue 10 deliverable 3's comparison: who made the demos, everything else equal (the recipe of
#: `pp100_hold1`: PickPlace, 100 demos ending 1 s into success, ACT chunk 80 / 40 action steps,
#: 4000 steps, the same 50 held-out eval seeds)
SOURCE_RECIPE = {"task": "pick-place", "policy": "act", "obs": "state", "demos": 100,
                 "success_hold_s": 1.0, "train_steps": 4000}  # fmt: skip
SOURCE_WHO = {
    "expert": "the scripted expert driving the env directly",
    "synthetic": "the OAT synthetic operator (hand landmarks through the OAT pipeline)",
    "keyboard": "the simulated person on the keyboard (`collect bench`'s operator model)",
    "spacemouse": "the simulated person on the SpaceMouse (the same model)",
}


def _mcnemar_p(b: int, c: int) -> float:
    """Exact two-sided McNemar p for b vs c discordant pairs."""
    from math import comb

    n, k = b + c, min(b, c)
    if n == 0:
        return 1.0
    return min(1.0, 2 * sum(comb(n, i) for i in range(k + 1)) / 2**n)


def source_runs(runs: list[dict]) -> dict[str, dict]:
    """{source: its run at SOURCE_RECIPE} (the last by file name per source)."""
    rows = {}
    for r in runs:
        pa = r.get("policy_args", {})
        if (
            all(r.get(k) == v for k, v in SOURCE_RECIPE.items())
            and int(pa.get("chunk_size", 0)) == 80  # "80" where `--policy-arg` recorded it
            and int(pa.get("n_action_steps", 0)) == 40
            and not r.get("eval_policy_args")
            and r["eval_seeds"][:1] == [100000]
            and len(r["eval_seeds"]) == 50
        ):
            rows[r["source"]] = r  # the last by file name: a re-run replaces its source's row
    return rows


def source_table(runs: list[dict]) -> str:
    """One row per demo source at SOURCE_RECIPE (deliverable 3); '' until two sources ran."""
    rows = source_runs(runs)
    if len(rows) < 2:
        return ""
    ref = rows.get("synthetic")
    lines = [
        "### Who made the demos: the same recipe on four sources (issue 10, deliverable 3)\n",
        "PickPlace, 100 demos each (each ending 1 s into its success), state-only ACT (no VAE, "
        "chunk 80, 40 action steps, batch 64, lr 3e-4), 4000 steps, evaluated on the same 50 "
        "held-out seeds 100000..100049. p: exact McNemar test against the synthetic operator's "
        "policy on the same seeds (only-this / only-synthetic successes). Figure: "
        "`uv run python -m benchmarks.il.plot --sources` -> `results/il/pick-place_sources.png`."
        "\n",
        "| source | who demonstrates | train [min] | loss | success | vs synthetic | p |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: |",
    ]
    for src, who in SOURCE_WHO.items():
        r = rows.get(src)
        if r is None:
            lines.append(f"| {src} | {who} | - | - | not run | - | - |")
            continue
        vs, p = "-", "-"
        if ref is not None and src != "synthetic":
            a, b = r["successes"], ref["successes"]
            only_a = sum(x and not y for x, y in zip(a, b, strict=True))
            only_b = sum(y and not x for x, y in zip(a, b, strict=True))
            vs, p = f"{only_a} / {only_b}", f"{_mcnemar_p(only_a, only_b):.2g}"
        lines.append(
            f"| {src} | {who} | {r['train_wall_s'] / 60:.0f} | "
            f"{r.get('final_loss') or 'n/a'} | **{r['pc_success']:.0f} %** | {vs} | {p} |"
        )
    return "\n".join(lines) + "\n"


def load(results: Path = RESULTS) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted(results.glob("*.json"))]


def markdown(results: Path = RESULTS) -> str:
    runs = load(results)
    head = (
        "### Imitation learning: lerobot-train -> lerobot-eval (CPU)\n\n"
        "Each row is one `uv run python -m benchmarks.il.run ...` (the command is in its JSON "
        "under `benchmarks/results/il/`): demos recorded with `collect`, cameras dropped with "
        "`lerobot-edit-dataset`, trained with `lerobot-train`, evaluated with `lerobot-eval` in "
        "`gym_oat/<Task>-v0` (`obs_type=state`, or `pixels_agent_pos` where the settings name "
        "cameras; the task's full time limit) on seeds disjoint "
        "from the demos' (a *fit check* evaluates on the demos' own seeds: a diagnostic, not a "
        "result).\n"
    )
    if not runs:
        return head + "\nNo evaluated run recorded yet (see the notes below).\n" + NOTES
    lines = [
        "| task | policy | settings | actions | source | demos | train steps | train [min] | "
        "loss | eval on | eval seeds | success | target |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in sorted(runs, key=lambda r: (r["task"], r["policy"], r["demos"], r["train_steps"])):
        fit = r.get("eval_on", "").startswith("training")
        target = TARGETS.get(r["task"])
        lines.append(
            f"| {r['task']} | {r['policy']} | {_settings(r)} | {r.get('actions', 'absolute')} | "
            f"{r['source']} | "
            f"{r['demos']} | {r['train_steps']} | "
            f"{r['train_wall_s'] / 60:.0f} | {r.get('final_loss') or 'n/a'} | "
            f"{'fit check' if fit else 'held-out'} | {_seeds(r['eval_seeds'])} | "
            f"**{r['pc_success']:.0f} %** of {len(r['eval_seeds'])} | "
            f"{'-' if fit or target is None else f'>= {target} %'} |"
        )
    sources = source_table(runs)
    return head + "\n" + "\n".join(lines) + "\n" + (f"\n{sources}" if sources else "") + NOTES


if __name__ == "__main__":
    sys.stdout.write(markdown())
