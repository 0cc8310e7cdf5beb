# Budget study (docs/studies.md): the full model and the Base MLP trained for multiples of
# the default budget (43 200 team-steps, 9 000 updates), scored on the validation fields.
# One run per model and seed goes to its largest multiple and keeps a snapshot at each
# smaller one (train.snapshots; nothing in a run depends on its length).
multiples: [1, 2, 4, 8, 16]
runs:
  full: {seeds: [0, 1], up_to: 16}
  mlp_base: {seeds: [0, 1], up_to: 16}
controllers: [tracking, observer]
set:
  train.val_fields: 5
  train.eval_split: val
  train.eval_every: 43200
  train.checkpoint_every: 86400  # a resume state holds the replay (up to 0.5 GB here)
  evaluation.split: val
  evaluation.episodes: 15
  evaluation.batch_envs: 15
