"""What the physics is made of, independent of how a rod is discretised: the stress criteria
(criteria), and (see the package layout in the README) the material, the boundary objects, the
rod models' state schema and the strength statistics."""
