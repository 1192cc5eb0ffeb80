# The bundled model's pipeline with the moving average (tiny-near-ema.yaml) and true returns on glass and metal
# (`train.true_returns`, session 35): half of a training frame's transparent and specular objects get their true
# depth on 30-100 % of their pixels, in patches. Why: the real D435 returns the upper third of a standing PET
# bottle within ~8 mm (session 32, objects_real_d435_raw_returns.json) where the engine's sensor is 68 mm off, so a
# network trained on the engine does not learn to keep a good return on glass.
base: tiny
model:
  input:
    fill: inpaint_near
train:
  ema_decay: 0.998
  true_returns:
    p: 0.5
    fraction: [0.3, 1.0]
    blob_px: 12.0
    noise: 0.005
