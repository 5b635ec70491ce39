;; This domain encodes the domain of a concurrent
;; systems, especially communication protocols
;; (c) Stefan Edelkamp, 2004
(define (domain protocol)
(:requirements :negative-preconditions :disjunctive-preconditions :derived-predicates :typing :equality)
(:types process proctype state queue transition
        number_ message
        queuetype queue-state
        - object
)
(:predicates
   (is-a-queue ?q - queue ?pt - queuetype)
   (is-a-process ?q - process ?pt - proctype)
   (at-process ?p - process ?s - state)
   (trans ?pt - proctype ?t - transition ?s1 ?s2 - state)
   (writes ?p - process ?q - queue ?t - transition)
   (reads ?p - process ?q - queue ?t - transition)
   (enabled ?p - process ?t - transition)
   (pending ?p - process)
   (activate ?p - process ?t - transition)
   (queue-next ?qt - queuetype ?qs1 ?qs2 - queue-state)
   (queue-head ?q - queue ?qs - queue-state)
   (queue-tail ?q - queue ?qs - queue-state)
   (advance-tail ?q - queue)
   (advance-head ?q - queue)
   (settled ?q - queue)
   (blocked ?p - process)
   (blocked-trans ?p - process ?t - transition)
   (queue-msg ?q - queue ?p - queue-state ?m - message)
   (queue-head-msg ?q - queue ?m - message)
   (queue-tail-msg ?q - queue ?m - message)
   (trans-msg ?t - transition ?m - message)
   (inc ?n1 ?n2 - number_)
   (dec ?n1 ?n2 - number_)
   (queue-size ?q - queue ?n1 - number_)
   (queue-max ?qt - queuetype ?n1 - number_)
   (is-zero ?n1 - number_)
   (is-not-zero ?n1 - number_)
   (is-max ?qt - queuetype ?n1 - number_)
   (is-not-max ?qt - queuetype ?n1 - number_)
)

(:action queue-read
   :parameters (?p - process
                ?t - transition
                ?q - queue
                ?m - message
   )
   :precondition
      (and
        (activate ?p ?t)
        (settled ?q)
        (reads ?p ?q ?t)
        (queue-head-msg ?q ?m)
        (trans-msg ?t ?m)
      )
    :effect
      (and
         (not (activate ?p ?t))
        (advance-head ?q)
        (not (settled ?q))
        (enabled ?p ?t)
      )
)

(:derived (blocked ?p - process)
   (and
     (exists (?s - state)
      (exists (?pt - proctype)
        (and
        (at-process ?p ?s)
        (is-a-process ?p ?pt)
        (forall (?t - transition)
          (or (forall (?s2 - state)
                  (not (trans ?pt ?t ?s ?s2)))
             (blocked-trans ?p ?t)))
        ))))
)

(:derived (blocked-trans ?p - process ?t - transition)
   (and
     (exists (?q - queue)
      (exists (?m - message)
       (exists (?n - number_)
        (and (activate ?p ?t)
          (reads ?p ?q ?t)
          (settled ?q)
        (trans-msg ?t ?m)
        (queue-size ?q ?n)
        (is-zero ?n)
          )))
         ))
   )

(:derived (blocked-trans ?p - process ?t - transition)
   (and
     (exists (?q - queue)
      (exists (?qt - queuetype)
       (exists (?m - message)
        (exists (?n - number_)
         (and
          (activate ?p ?t)
          (writes ?p ?q ?t)
          (settled ?q)
          (trans-msg ?t ?m)
          (is-a-queue ?q ?qt)
        (queue-size ?q ?n)
        (is-max ?qt ?n)
          ))))
          ))
   )

(:derived (blocked-trans ?p - process ?t - transition)
     (and
        (exists (?q - queue)
        (exists (?m - message)
        (exists (?n - message)
          (and (activate ?p ?t)
               (reads ?p ?q ?t)
               (settled ?q)
               (trans-msg ?t ?m)
               (queue-head-msg ?q ?n)
               (not (= ?m ?n))
           )))           )))

(:action queue-write
   :parameters (?p - process
                ?t - transition
                ?q - queue
                  ?m - message
   )
   :precondition
      (and
        (activate ?p ?t)
        (settled ?q)
        (writes ?p ?q ?t)
        (trans-msg ?t ?m)
      )
   :effect
      (and
       (not (activate ?p ?t))
       (enabled ?p ?t)
       (not (settled ?q))
       (advance-tail ?q)
       (queue-tail-msg ?q ?m)
      )
)

(:action advance-queue-head
   :parameters (?q - queue ?qt - queuetype
                  ?qs1 ?qs2 - queue-state
                  ?m - message ?n1 ?n2 - number_
)
   :precondition
     (and
        (queue-next ?qt ?qs1 ?qs2)
        (is-a-queue ?q ?qt)
        (queue-head ?q ?qs1)
        (advance-head ?q)
        (queue-msg ?q ?qs2 ?m)
      (queue-size ?q ?n1)
       (dec ?n1 ?n2)
      )
   :effect
     (and
        (settled ?q)
        (queue-head ?q ?qs2)
        (not (advance-head ?q))
        (not (queue-head ?q ?qs1))
        (queue-head-msg ?q ?m)
         (not (queue-size ?q ?n1))
         (queue-size ?q ?n2)
      )
)

(:action advance-empty-queue-tail
   :parameters (?q - queue ?qt - queuetype
                ?qs1 ?qs2 - queue-state
                ?m ?m1 - message ?n1 ?n2 - number_
)
   :precondition
     (and
        (queue-next ?qt ?qs1 ?qs2)
        (is-a-queue ?q ?qt)
        (queue-tail ?q ?qs1)
        (advance-tail ?q)
      (queue-tail-msg ?q ?m)
      (queue-head-msg ?q ?m1)
      (queue-size ?q ?n1)
      (inc ?n1 ?n2)
      (is-zero ?n1)
     )
   :effect
     (and
        (settled ?q)
        (not (advance-tail ?q))
      (queue-tail ?q ?qs2)
      (not (queue-tail ?q ?qs1))
      (queue-msg ?q ?qs2 ?m)
      (queue-head-msg ?q ?m)
      (not (queue-head-msg ?q ?m1))
      (queue-size ?q ?n2)
      (not (queue-size ?q ?n1))
     )
)

(:action advance-non-empty-queue-tail
   :parameters (
        ?q - queue ?qt - queuetype
          ?qs1 ?qs2 - queue-state
        ?m - message
        ?n1 ?n2 - number_
)
   :precondition
     (and
         (queue-next ?qt ?qs1 ?qs2)
         (is-a-queue ?q ?qt)
         (queue-tail ?q ?qs1)
         (advance-tail ?q)
       (queue-tail-msg ?q ?m)
       (queue-size ?q ?n1)
       (inc ?n1 ?n2)
       (is-not-zero ?n1)
     )
   :effect
     (and
          (settled ?q)
          (not (advance-tail ?q))
        (queue-tail ?q ?qs2)
        (not (queue-tail ?q ?qs1))
        (queue-msg ?q ?qs2 ?m)
        (not (queue-size ?q ?n1))
        (queue-size ?q ?n2)
     )
)

(:action perform-trans
   :parameters (?p - process
                  ?pt - proctype
                ?t - transition ?s1 ?s2 - state
   )
   :precondition
      (and
        (forall (?q - queue) (settled ?q))
        (trans ?pt ?t ?s1 ?s2)
        (enabled ?p ?t)
        (at-process ?p ?s1)
      )
   :effect
      (and
        (at-process ?p ?s2)
        (not (at-process ?p ?s1))
        (not (enabled ?p ?t))
        (pending ?p)
      )
)

(:action activate-trans
   :parameters (?p - process
                ?pt - proctype
                ?t - transition ?s1 ?s2 - state
   )
   :precondition
      (and
        (forall (?q - queue) (settled ?q))
        (trans ?pt ?t ?s1 ?s2)
        (is-a-process ?p ?pt)
        (at-process ?p ?s1)
        (pending ?p)
      )
   :effect
      (and
        (activate ?p ?t)
        (not (pending ?p))
      )
)
)
