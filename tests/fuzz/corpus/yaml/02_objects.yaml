# Graspable objects: mostly cylindrical, of known size (the paper's assumption).
# Each entry's fields are all required. Units: metres, kilograms.
#   name        text, one word, unique
#   diameter_m  m, [0.005, 0.5]
#   height_m    m, [0.01, 1.0]
#   mass_kg     kg, [0.001, 10]
#   colour      text, what the label looks like (for people; not used by code)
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
