; expect error at ":types#2": duplicate :types section
(define (domain bw)
  (:requirements :strips :typing)
  (:types block) (:types table)
  (:predicates (on ?x - block ?y - block) (clear ?x - block) (handempty) (holding ?x - block))
  (:action stack
    :parameters (?x ?y - block)
    :precondition (and (holding ?x) (clear ?y))
    :effect (and (not (holding ?x)) (not (clear ?y)) (clear ?x) (handempty) (on ?x ?y))))
