# The paper's comparison (SPEC sections 3-4): the fuzzy reward of Table 1 against the
# MathWorks example's constant-values reward, trained on the same map over several seeds and
# evaluated on every test map. Paths are relative to this file.
#
#   fuzzynav experiment experiments/paper.yaml --out runs/paper                  # profile paper: hours
#   fuzzynav experiment experiments/paper.yaml --profile steps-40k --out runs/paper-40k
#   fuzzynav experiment experiments/paper.yaml --profile large --out runs/paper-large
#   fuzzynav experiment experiments/paper.yaml --profile quick --out runs/quick  # ~3 minutes
#
# The (rulebook, seed) trainings are packed into populations, one per worker: each worker trains
# its agents in lockstep, in one batched update (agents/population). No number depends on the
# packing; `training.population_size: N` caps the agents per population.
name: paper
description: fuzzy (Table 1) vs constant-values reward, DDPG on fuzzynav/Avoid-v0

rulebooks:
  fuzzy:
    path: ../rulebooks/paper.fz
    paper: {success_rate: 0.71, path_length_m: 35, execution_time_s: 120}
  constant:
    path: ../rulebooks/constant.fz
    paper: {success_rate: 0.39, path_length_m: 25, execution_time_s: 97}

seeds: [0, 1, 2]

training:
  map: simple
  task: avoid
  preset: matlab           # the MathWorks agent (SPEC section 3); profile 'large' for the other
  checkpoint_every: 25     # episodes between checkpoints: what an interrupted run loses at most
  config:                  # any agents.config.Config field (as `fuzzynav train --set`)
    num_envs: 1            # one robot: MATLAB's setting, and resume is exact

evaluation:
  tasks: 6000              # navigation tasks per map, as the paper
  seed: 12345              # the task starts; the same tasks for every agent
  num_envs: 64
  trajectories: 20
  maps:
    simple: simple
    complex: complex
    office: office
    willow: {map: ../../shared/maps/willow_garage/willow-2010-02-18-0.10.yaml, optional: true}

trajectories_map: office

default_profile: paper

profiles:
  # paper: the paper's budget, the default: hours. Run on 17 Dec 2026 as one population of the 6
  # agents on one core (`--workers 1`), resumed after each stop: 3.55-4.92 M steps per agent, 6.5 h
  # of training (with the other core busy), then 24 evaluations of 6000 tasks in 18 min; 6.8 h in
  # all. docs/results.md has its table. On 2 workers (populations of 3 side by side) it should take
  # about half (not measured).
  paper:
    training:
      episodes: 6000       # per agent, as the paper (MATLAB allows up to 10000)
      config:              # ...or MathWorks' stop criterion, whichever comes first:
        average_window: 50         # ScoreAveragingWindowLength
        stop_average_reward: 400   # StopTrainingValue: average episode reward over the window. SPEC says only
                                   # "a threshold"; 400 is our reading of the MathWorks example, not confirmed
  steps-40k:               # the budget of the README's first results table: 40 000 steps per agent
    training:
      steps: 40000
  quick:                   # the README main command: under 4 minutes on 2 cores, install included
    seeds: [0, 1]
    training:
      steps: 5000
      config: {random_steps: 1000, learning_starts: 1000}
    evaluation:
      tasks: 200
  large:                   # the 40 000-step comparison with larger networks (preset 'large'): it learned less
    training:
      preset: large
      steps: 40000
