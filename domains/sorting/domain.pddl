; Object Sorting: items of several categories lie on the table or in containers; a task
; puts every item into the container its category is mapped to.  The gripper holds one
; item at a time, as in the block world: pick an item from the table or from a container,
; put it into a container or onto the table.  Categories are visual (the simulator draws
; them as different shapes and colours); the planner only sees item and container names.
(define (domain sorting)
  (:requirements :strips :typing)
  (:types item container)
  (:predicates (in ?i - item ?c - container)
               (ontable ?i - item)
               (holding ?i - item)
               (handempty))

  (:action pick-from-table
    :parameters (?i - item)
    :precondition (and (ontable ?i) (handempty))
    :effect (and (holding ?i) (not (ontable ?i)) (not (handempty))))

  (:action pick-from-container
    :parameters (?i - item ?c - container)
    :precondition (and (in ?i ?c) (handempty))
    :effect (and (holding ?i) (not (in ?i ?c)) (not (handempty))))

  (:action put-in
    :parameters (?i - item ?c - container)
    :precondition (holding ?i)
    :effect (and (in ?i ?c) (handempty) (not (holding ?i))))

  (:action put-on-table
    :parameters (?i - item)
    :precondition (holding ?i)
    :effect (and (ontable ?i) (handempty) (not (holding ?i)))))
