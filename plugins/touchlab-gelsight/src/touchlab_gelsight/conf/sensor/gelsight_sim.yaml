# Simulated GelSight/DIGIT-style RGB sensor (touchlab_gelsight.sensor): a domed gel pressed by the
# object, shaded by three coloured lights (Phong model as in TACTO, Wang et al., RA-L 2022).
_target_: touchlab_gelsight.sensor.GelSightSim
name: gelsight_sim
pad_radius_mm: 14.0          # radius of the gel's circular footprint (the image shows its bounding square)
gel_sag_mm: 4.0              # height of the gel's rim above its tip (a dome; the task's 3.5 mm taps leave the rim free)
gel_sigma_mm: 0.8            # the elastomer's smoothing of the indentation (Gaussian σ)
sample_spacing_mm: 0.25      # grid on which the object height under the gel is sampled
height_source: raster        # raster (object height map, no GL) | depth_camera (MuJoCo render)
image_size: [128, 128]
light_elevation_deg: 30.0    # the LEDs' elevation above the gel plane (grazing light)
light_azimuth_deg: [90.0, 210.0, 330.0]   # red, green, blue light directions in the image (0 = right, 90 = up)
ambient: 0.35                # the background's brightness under ambient light alone
diffuse: 0.6                 # Lambertian weight of each coloured light
specular: 0.2                # Phong specular weight
shininess: 12.0              # Phong exponent
markers: false               # a grid of dark dots, moved by the gel's lateral stretch
marker_spacing_mm: 2.5
marker_radius_mm: 0.35
marker_stretch: 2.0          # lateral dot motion per unit of indentation slope, times the gel's indentation (m/m)
noise_std: 2.0               # pixel noise (grey levels, each channel)
seed: 0
