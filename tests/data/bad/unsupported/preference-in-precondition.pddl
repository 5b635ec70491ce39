; expect unsupported at "preference": preferences
(define (domain bw)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (handempty) (holding ?x - block))
  (:action stack
    :parameters (?x ?y - block)
    :precondition (and (preference p1 (holding ?x)) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y))))
