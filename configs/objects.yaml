# Graspable objects: mostly cylindrical, of known size (the paper's assumption).
# Each entry's fields are all required; they are documented once, here.
# The simulated scene (sim/grasp_scene.xml) has a body of the same name, size and mass
# for each (SimCell refuses a scene that disagrees: checkSceneObjects, sim_cell.h).
#   name        text, one word, unique; the MJCF body, free joint and label texture's name
#   diameter_m  m, range [0.005, 0.5], outer diameter of the cylinder
#   height_m    m, range [0.01, 1], height standing upright
#   mass_kg     kg, range [0.001, 10], total mass
#   colour      text, what the label looks like (for people; not used by code)
default_object: water_bottle          # text, one of the names below: the object grasped when a command names none
objects:
  - name: water_bottle
    diameter_m: 0.070
    height_m: 0.230
    mass_kg: 0.40
    colour: blue label with white text band on clear plastic
  - name: soda_can
    diameter_m: 0.066
    height_m: 0.122
    mass_kg: 0.35
    colour: red can with white logo
  - name: coffee_can
    diameter_m: 0.100
    height_m: 0.150
    mass_kg: 0.45
    colour: brown and gold label
  - name: mug
    diameter_m: 0.082
    height_m: 0.095
    mass_kg: 0.30
    colour: white with green pattern
  - name: detergent_bottle
    diameter_m: 0.090
    height_m: 0.270
    mass_kg: 0.50
    colour: orange label with blue text
