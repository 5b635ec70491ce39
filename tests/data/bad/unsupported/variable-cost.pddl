; expect unsupported at "total-cost) ?x+12": an action cost must be a number or a function term
(define (domain bw)
  (:requirements :strips :typing)
  (:types block)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (handempty) (holding ?x - block))
  (:action stack
    :parameters (?x ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y) (increase (total-cost) ?x))))
