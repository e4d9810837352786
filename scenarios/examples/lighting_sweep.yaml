# Lighting sweep: day / dusk / night (with artificial spots at night) and the thesis's dataset
# augmentation (§2.8, Fig. 2.20): brightness/contrast changed with Schlick's bias and gain to
# simulate the end of the day and the weather. 20 samples per time of day.
version: 1
base: lighting_base.yaml
seed: 30
samples: 20
grid:
  environment.time: [day, dusk, night]
random:
  camera.bias: {uniform: [0.3, 0.7]}
  camera.gain: {uniform: [0.3, 0.7]}
  environment.sky: {choice: [clear, overcast]}
