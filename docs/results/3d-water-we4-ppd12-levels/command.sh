#!/bin/sh
# issue 18 item 4: the water drop (We 4.1) at 12 per d0 with the stop-47 defaults, two levels (T = 4, f = 0.75), to 1 t* after the load; checkpoints every 10 min
exec ${DROPSPH:-dropsph} run cases/paper/water-u22.5.toml --out w12 \
 --set droplet.resolution=12 --set droplet.channel_length=11.0 --set droplet.position=3.6 \
 --set droplet.symmetry=quarter --set droplet.relax_time=1.27e-5 --set droplet.load_duration=1.0 \
 --set droplet.levels=2 --set droplet.transition=4.0 --set droplet.ramp_inside=0.75 \
 --set case.frame_interval=1.27e-6 --set case.checkpoint_wall_interval=600 "$@"
